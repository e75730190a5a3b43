# CSV and TensorBoard: `tensorboard --logdir outputs/train`.
defaults:
  - csv
  - tensorboard
