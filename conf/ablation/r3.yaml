# @package _global_
# Risk labels from occupancy (R3) only.
name: r3
data:
  risk_sources: [R3]
