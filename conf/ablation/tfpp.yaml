# @package _global_
# TF++-style baseline, multi-frame: same encoder, aux losses in both stages, no map or risk head.
name: tfpp
model:
  heads:
    static: null
    risk: null
train:
  stage2_aux: true
