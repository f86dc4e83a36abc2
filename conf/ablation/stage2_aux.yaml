# @package _global_
# DRiF with the auxiliary losses kept in stage 2.
name: stage2_aux
train:
  stage2_aux: true
