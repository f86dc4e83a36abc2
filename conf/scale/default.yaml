# Full 220-route evaluation suite; data and epochs sized for a 2-core CPU.
name: default
eval_routes: 220
train_routes: 220
stage1_epochs: 4
stage2_epochs: 6
batch_size: 32
