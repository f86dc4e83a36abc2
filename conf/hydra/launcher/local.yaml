# Local parallel sweeps: python -m drif.run -m hydra/launcher=local '+ablation=glob(*)' seed=0,1,2
defaults:
  - joblib
n_jobs: 2
