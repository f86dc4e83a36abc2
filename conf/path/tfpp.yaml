# @package model.heads.plan.path
# TF++'s path checkpoints (path=tfpp; the default, conf/config.yaml): the plan head also
# predicts the expert's future path every `spacing` m (drif.dataset.path_target), and the shared
# controller steers along it; the target speed still comes from the plan.
# See drif.config.PathConfig and results/recovery/README.md.
n_points: 20
spacing: 1.0
