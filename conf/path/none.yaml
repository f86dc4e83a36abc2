# @package model.heads.plan
# No path checkpoints: the controller steers along the time-spaced waypoints, as in every run of
# results/blind_recipe/ and results/paper_recipe/ (the default, path=tfpp, adds them).
path: null
