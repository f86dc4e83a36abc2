# The embedded default: DRiF (multi-frame, R1+R2+R3, relative, static map on) at the default scale,
# with the model blind to the ego's own motion (blind: motion; blind=none gives the paper's literal
# inputs, see README "The default recipe"). Variants are deltas in conf/ablation/
# (python -m drif.run +ablation=<name>).
defaults:
  - drif_schema
  - scale: default
  - blind: motion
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
