# Validation only from a given (zero-based) epoch on, at the trainer's val_check_interval: a schedule fixed before the
# run, as MLPerf Training's time-to-quality rules allow (posenet_lab/training/validation_start.py). The epochs before
# it log no val/* rows and write no best checkpoint. Selected beside the others:
#   callbacks=[no_progress,stop_at_target,validation_start] callbacks.validation_start.first_epoch=3
validation_start:
  _target_: posenet_lab.training.validation_start.ValidationStart
  first_epoch: ???                     # required: the first epoch (counted from 0) that is validated
  max_epochs: ${trainer.max_epochs}    # checked against first_epoch before any work starts
