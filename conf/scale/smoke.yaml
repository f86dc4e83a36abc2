# The whole pipeline end to end, small: one route per scenario type. The tests use it.
name: smoke
eval_routes: 14
