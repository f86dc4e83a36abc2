name: r3
seed: 11
force: false
progress: false
paths:
  results: results/source_seeds
  cache: cache/sweep_pinned_clean
scale:
  name: default
  eval_routes: 220
  train_routes: 220
  stage1_epochs: 3
  stage2_epochs: 2
  batch_size: 32
  dense_stride: 1
bench:
  seed: 2024
  n_routes: 220
  workers: 0
  suite_file: null
  scenarios: null
  contacts: overlap
agent:
  kind: drif
  checkpoint: null
  creep: null
  smooth: null
data:
  train_routes: 220
  stride: 2
  frames: 4
  risk_sources:
  - R3
  grid:
    x_min: -16.0
    x_max: 64.0
    y_min: -24.0
    y_max: 24.0
    res: 1.0
  val_fraction: 0.1
  workers: 0
  perturb: null
  waypoint_dt: 0.4
model:
  encoder:
    kind: small_cnn
    width: 32
  heads:
    aux:
      n_rays: 360
      hidden: 32
    static:
      classes: 5
      hidden: 16
    risk:
      supervision: relative
      gamma: 1.0
      hidden: 16
    plan:
      n_waypoints: 8
      decoder: mlp
      path:
        n_points: 20
        spacing: 1.0
  blind:
  - speed
  - accel
  - yaw_rate
  dense_stride: 1
train:
  stage1:
    epochs: 3
    lr: 0.0003
    batch_size: 32
    weight_decay: 0.01
    schedule: epoch
    ema: null
  stage2:
    epochs: 2
    lr: 0.0003
    batch_size: 32
    weight_decay: 0.01
    schedule: epoch
    ema: null
  stage2_aux: false
  init_from: stage1
  device: auto
  loss_weights:
    plan: 1.0
    aux: 1.0
    map: 1.0
    risk: 1.0
  augment: null
