# The paper's schedule: the learning rate multiplied by gamma at each milestone (epochs; 25 in all).
# `interval` (epoch | step) is how often the scheduler steps; the rest goes to the torch class.
_target_: torch.optim.lr_scheduler.MultiStepLR
_partial_: true
milestones: [5, 10, 15, 20]
gamma: 0.5
interval: epoch
