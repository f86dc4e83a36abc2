# @package model.heads
# The static and risk heads' full-resolution part 16 channels wide (the default since 2026-12-19,
# conf/config.yaml): stage 2 trains in about 0.6x the time of 32 channels, with no measurable
# change in DS over three seeds (results/dense_hidden/), and the default sweep needs it to fit
# its 6 h budget (results/sweep_narrow_heads/). The aux head stays at 32: at 16 stage 1 failed.
# A variant without one of these heads (wo_static, wo_risk, the TF++ rows) sets it to null after this.
static:
  hidden: 16
risk:
  hidden: 16
