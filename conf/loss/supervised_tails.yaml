# Supervised with a quadratic tail: Charbonnier (a smooth L1) for small errors, a squared error beyond `crossover`
# (posenet_lab/losses/supervised_tails.py): precise medians, and the mean rather than one mode on ambiguous pairs.
defaults:
  - supervised
  - _self_

_target_: posenet_lab.losses.supervised_tails.SupervisedTailsLoss
crossover: 0.05   # |error| (distance-scaled) where the square's gradient equals the L1's
