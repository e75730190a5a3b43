model_checkpoint:           # the best epoch by val/epe: RUN_DIR/checkpoints/epoch_NNN.ckpt
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: "epoch_{epoch:03d}"
  monitor: val/epe          # mean over axes of the RMSE of the world-frame EPE
  mode: min
  save_top_k: 1
  save_last: false          # see last_checkpoint: Lightning >= 2.6 refreshes save_last only when the best changes
  auto_insert_metric_name: false
  save_on_train_epoch_end: false  # after every validation (an epoch may have several, or none: validation_start.yaml)
last_checkpoint:            # the end of every epoch, improved or not: RUN_DIR/checkpoints/last.ckpt (resume from it)
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: last
  monitor: null
  save_top_k: 1
  every_n_epochs: 1
  enable_version_counter: false
  save_on_train_epoch_end: true   # at the end of every epoch, however often it is validated
learning_rate_monitor:
  _target_: lightning.pytorch.callbacks.LearningRateMonitor
  logging_interval: epoch
rich_progress_bar:
  _target_: lightning.pytorch.callbacks.RichProgressBar
