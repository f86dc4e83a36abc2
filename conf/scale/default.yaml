# Full 220-route evaluation suite.
name: default
eval_routes: 220
