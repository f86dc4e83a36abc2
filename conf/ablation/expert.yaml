# @package _global_
# The privileged rule-based expert (our PDM-Lite): the expert row of Table I.
name: expert
agent:
  kind: expert
