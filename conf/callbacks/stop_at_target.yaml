# Time to quality, as MLPerf Training measures it: training ends with the first validation whose val/epe is at or
# below the threshold (the best checkpoint is then tested and exported as usual; a run that never reaches it runs
# all its epochs). Selected beside the others, with the threshold it needs:
#   callbacks=[no_progress,stop_at_target] callbacks.stop_at_target.stopping_threshold=0.0177
stop_at_target:
  _target_: lightning.pytorch.callbacks.EarlyStopping
  monitor: val/epe
  mode: min
  stopping_threshold: ???   # required: the val/epe to stop at
  patience: 1000000         # never for want of improvement: only the threshold (or a non-finite val/epe) stops
  verbose: true
  check_on_train_epoch_end: false  # after every validation (an epoch may have several, or none: validation_start.yaml)
