# @package _global_
# Sanity row: never moves (DS close to 0).
name: sanity_stop
agent:
  kind: sanity_stop
