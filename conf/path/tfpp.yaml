# @package model.heads.plan.path
# TF++'s path checkpoints (beyond the committed runs): the plan head also predicts the expert's
# future path every `spacing` m (drif.dataset.path_target), and the shared controller steers along
# it; the target speed still comes from the plan. See drif.config.PathConfig.
n_points: 20
spacing: 1.0
