# Full 220-route evaluation suite; data and epochs sized for a 2-core CPU.
name: default
eval_routes: 220
train_routes: 220
stage1_epochs: 3
stage2_epochs: 2
batch_size: 32
dense_stride: 1
