model_checkpoint:
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: "epoch_{epoch:03d}"
  monitor: val/epe          # mean over axes of the RMSE of the world-frame EPE
  mode: min
  save_top_k: 1
  save_last: true
  auto_insert_metric_name: false
learning_rate_monitor:
  _target_: lightning.pytorch.callbacks.LearningRateMonitor
  logging_interval: epoch
rich_progress_bar:
  _target_: lightning.pytorch.callbacks.RichProgressBar
