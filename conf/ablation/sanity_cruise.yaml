# @package _global_
# Sanity row: keeps its lane and start speed, reacts to nothing.
name: sanity_cruise
agent:
  kind: sanity_cruise
