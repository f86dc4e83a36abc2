# SLURM sweeps through submitit: python -m drif.run -m hydra/launcher=slurm '+ablation=glob(*)' seed=0,1,2
defaults:
  - submitit_slurm
timeout_min: 720
cpus_per_task: 8
gpus_per_node: 1
tasks_per_node: 1
mem_gb: 32
nodes: 1
submitit_folder: ${paths.results}/.submitit/%j
