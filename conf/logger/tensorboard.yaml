tensorboard:
  _target_: lightning.pytorch.loggers.TensorBoardLogger
  save_dir: ${paths.output_dir}/tensorboard
  name: null
  version: null   # version_N: a resumed run never overwrites earlier logs
  default_hp_metric: false
