# The whole pipeline end to end, small: one route per scenario type. The tests use it.
name: smoke
eval_routes: 14
train_routes: 14
stage1_epochs: 1
stage2_epochs: 1
batch_size: 16
dense_stride: 1
