# An exponential moving average of the weights (posenet_lab/training/averaging.py: Lightning's WeightAveraging with
# torch's AveragedModel): after every optimizer step avg <- decay * avg + (1 - decay) * weights. Validation, the
# checkpoints' state_dict (hence the best checkpoint, the test and the export) and the network left after training
# are the average; the checkpoints also keep the current weights, so a resumed run goes on with both. With decay
# 0.999 the average spans about the last 1,000 steps of 16 pairs (16,000 pairs; reference_batch_size below).
# Selected beside the others:
#   callbacks=[no_progress,stop_at_target,ema] callbacks.ema.decay=0.9995
ema:
  _target_: posenet_lab.training.averaging.EMAWeightAveraging
  decay: 0.999
  update_every_n_steps: 1
  update_starting_at_step: null  # the first optimizer step (zero-based) that updates the average; null: the first
  # decay is for steps of this many pairs (the paper's batch); at another global batch G the average uses
  # decay ** (G / reference_batch_size), so that it spans the same pairs at any batch size. null: decay as given.
  reference_batch_size: 16
