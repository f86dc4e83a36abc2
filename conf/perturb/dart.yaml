# @package data.perturb
# DART-style recovery data (beyond the paper): while the expert collects, bursts of steering noise
# push the ego off its plan and the expert's recovery is logged; waypoints reached through the noise
# are not trained on. See drif.collect.PerturbConfig.
rate: 0.1
min_deg: 5.0
max_deg: 20.0
max_s: 1.5
