# @package _global_
# TF++-style baseline with single-frame input.
name: tfpp_single
data:
  frames: 1
model:
  heads:
    static: null
    risk: null
train:
  stage2_aux: true
