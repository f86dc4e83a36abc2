# @package _global_
# Absolute (regression of the handcrafted score) instead of relative risk supervision.
name: absolute
model:
  heads:
    risk:
      supervision: absolute
