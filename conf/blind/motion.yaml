# @package model
# Hide the ego's own motion (speed, acceleration, yaw rate) from the model: the copycat /
# inertia fix of Codevilla et al. (2019). It still sees the BEV history, the command and the
# navigation point; the controller still uses the measured speed. Beyond the paper, and the
# default recipe (conf/config.yaml); blind=none turns it off.
blind: [speed, accel, yaw_rate]
