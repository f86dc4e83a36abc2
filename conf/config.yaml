# The embedded default: DRiF (multi-frame, R1+R2+R3, relative, static map on) at the default scale,
# with the model blind to the ego's own motion (blind: motion; blind=none gives the paper's literal
# inputs), see README "The default recipe". The next recipe, whose runs are being made in
# results/path_recipe/, adds `path=tfpp data.waypoint_dt=0.4` (steering along predicted path
# checkpoints, and the waypoint spacing fixed). Variants are deltas in conf/ablation/
# (python -m drif.run +ablation=<name>).
defaults:
  - drif_schema
  - scale: default
  - blind: motion
  - path: none
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

name: drif
seed: 0

data:
  waypoint_dt: 0.5     # the committed runs' spacing, which was 0.4 s in fact (README, Status); the next recipe sets 0.4

hydra:
  output_subdir: null
  job:
    chdir: false
  run:
    dir: .
  sweep:
    dir: .
    subdir: .
