# @package model.heads
# The static and risk heads 32 channels wide, as in every run made before 2026-12-19
# (results/wide_heads_recipe/ and every other archive); dense_heads=wide
# composes their configs (32 is the schema's default, which hashes as before).
static:
  hidden: 32
risk:
  hidden: 32
