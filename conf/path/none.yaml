# @package model.heads.plan
# No path checkpoints: the controller steers along the time-spaced waypoints, as in every
# committed run of results/runs/ (the default; path=tfpp adds them).
path: null
