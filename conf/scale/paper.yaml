# The paper's data and epochs (for GPU machines); the benchmark is the full suite.
name: paper
eval_routes: 220
