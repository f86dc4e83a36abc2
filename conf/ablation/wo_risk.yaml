# @package _global_
# DRiF without the dynamic risk head.
name: wo_risk
model:
  heads:
    risk: null
