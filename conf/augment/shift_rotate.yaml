# @package train.augment
# Stage-2 shift/rotate augmentation (TF++ style; the paper trains without it). See drif.augment.
p: 0.5
max_shift_m: 1.0
max_yaw_deg: 10.0
