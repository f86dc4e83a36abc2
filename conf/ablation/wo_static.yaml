# @package _global_
# DRiF without the static-map head.
name: wo_static
model:
  heads:
    static: null
