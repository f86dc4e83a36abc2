# @package _global_
# DRiF multi-frame: R1+R2+R3, relative supervision, static map on, stage-2 aux off (the defaults).
name: drif
