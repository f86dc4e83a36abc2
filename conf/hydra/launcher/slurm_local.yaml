# The SLURM launcher's code path run with submitit's local executor (what the tests use).
defaults:
  - submitit_local
timeout_min: 60
cpus_per_task: 1
gpus_per_node: 0
tasks_per_node: 1
mem_gb: 4
nodes: 1
submitit_folder: ${paths.results}/.submitit/%j
