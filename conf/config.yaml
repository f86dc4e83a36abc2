# The embedded default: DRiF (multi-frame, R1+R2+R3, relative, static map on) at the default scale,
# with the model blind to the ego's own motion (blind: motion; blind=none gives the paper's literal
# inputs), steering along TF++'s path checkpoints (path: tfpp; path=none steers along the
# waypoints) and with 16-channel static and risk heads (dense_heads: narrow; dense_heads=wide
# gives the 32 channels of every run made before 2026-12-19, archived in results/wide_heads_recipe/
# and the other archives), see README "The default recipe". The training waypoints are
# 0.4 s apart (data.waypoint_dt, the schema's default). The earlier recipes' runs are archived:
# results/blind_recipe/ (path=none data.waypoint_dt=0.5) and results/paper_recipe/.
# Variants are deltas in conf/ablation/ (python -m drif.run +ablation=<name>).
defaults:
  - drif_schema
  - scale: default
  - blind: motion
  - path: tfpp
  - dense_heads: narrow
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
