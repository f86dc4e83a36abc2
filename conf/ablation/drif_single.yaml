# @package _global_
# DRiF with single-frame input.
name: drif_single
data:
  frames: 1
