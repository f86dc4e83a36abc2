# The paper's schedule (30 + 30 epochs, lr 3e-4) on more data; for GPU machines.
name: paper
eval_routes: 220
train_routes: 880
stage1_epochs: 30
stage2_epochs: 30
batch_size: 64
dense_stride: 1
