# The training config. The models issue only needs the model group; data, loss, trainer, loggers and the rest
# of the training platform are added by posenet_lab.train.
defaults:
  - model: icstn3
  - _self_
