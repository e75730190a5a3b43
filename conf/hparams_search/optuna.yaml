# @package _global_
# Hyper-parameter search with Optuna (pip install -e ".[optuna]"):
#   python -m posenet_lab.train -m hparams_search=optuna experiment=quickstart
# The released Hydra plugin pins optuna<3 (2.10.1); it works beside the rest with in-memory storage.
defaults:
  - override /hydra/sweeper: optuna



hydra:
  mode: MULTIRUN
  sweeper:
    _target_: hydra_plugins.hydra_optuna_sweeper.optuna_sweeper.OptunaSweeper
    storage: null
    study_name: posenet_lab
    n_jobs: 1
    direction: minimize
    n_trials: 20
    sampler:
      _target_: optuna.samplers.TPESampler
      seed: 1234
      n_startup_trials: 10
    params:
      optimizer.lr: interval(0.0001, 0.003)
      data.batch_size: choice(8, 16, 32)
