# The embedded default: DRiF (multi-frame, R1+R2+R3, relative, static map on) at the default scale,
# with the model blind to the ego's own motion (blind: motion; blind=none gives the paper's literal
# inputs) and steering along TF++'s path checkpoints (path: tfpp; path=none steers along the
# waypoints), see README "The default recipe". The training waypoints are 0.4 s apart
# (data.waypoint_dt, the schema's default). The earlier recipes' runs are archived:
# results/blind_recipe/ (path=none data.waypoint_dt=0.5) and results/paper_recipe/.
# Variants are deltas in conf/ablation/ (python -m drif.run +ablation=<name>).
defaults:
  - drif_schema
  - scale: default
  - blind: motion
  - path: tfpp
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

name: drif
seed: 0

hydra:
  output_subdir: null
  job:
    chdir: false
  run:
    dir: .
  sweep:
    dir: .
    subdir: .
