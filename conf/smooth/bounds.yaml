# @package agent.smooth
# Comfort limits on a learned agent's speed control (drif.control.SmoothConfig), set from
# Bench2Drive's smoothness bounds (drif.scoring.COMFORT_BOUNDS): the acceleration command is
# capped at the 2.40 m/s^2 bound and changes by at most 4.0 m/s^3 (the bound is 4.13), except
# that a brake harder than -4.0 m/s^2 (the bound is -4.05) is applied at once. The first try of
# results/comfort/: a cap at a strict bound fails it, and the jerk margin is too thin; the
# chosen limits are conf/smooth/comfort.yaml.
jerk_max: 4.0
accel_max: 2.4
brake_bypass: -4.0
