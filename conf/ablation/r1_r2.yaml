# @package _global_
# Risk labels from overlap and corridor (R1+R2).
name: r1_r2
data:
  risk_sources: [R1, R2]
