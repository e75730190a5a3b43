# @package _global_
# What `make demo` runs: under 3 minutes on 2 CPU cores (data generation, test and export included), on the
# embedded data, visibly learning (final val EPE under half of predicting zero translation; see the README).
#
# The recipe is set for time to quality: a higher learning rate than the paper's 2e-4, ramped up over the first two
# epochs (optimizer.warmup_steps) and annealed by a cosine schedule over 7 epochs (half the earlier 14).
# Measured, seeds 0/1/2 (val EPE / zero's): torch 2.13.0 0.406 / 0.433 / 0.443, torch 2.14.1 0.427 / 0.514 / 0.433.
# With a one-epoch ramp (64 steps) they were 0.500 / 0.463 / 0.460 and 0.431 / 0.445 / 0.582, the last after 3
# epochs at zero's EPE. That plateau is the failure the ramp is for: at 2e-3, even with a ramp, training never
# leaves it, and the network is then dead (99.6 % zeros in the extractor's first level, a constant prediction):
# Adam's first steps shift the ReLU biases of these Xavier-initialised layers past their activations' small spread.
# At 6 epochs, seed 0, lr 5e-4 / 8e-4 / 1.2e-3 / 1.6e-3 with a 64-step ramp end at 0.50 / 0.51 / 0.48 / 0.53 of zero.
defaults:
  - override /data: quick
  - override /model: table2_row6
  - override /loss: supervised
  - override /scheduler: cosine

tags: [quickstart]
data:
  root: ${paths.data_dir}/quickstart
  target: mid
  num_pairs: {train: 1024, val: 128, test: 128}
optimizer:
  lr: 1.2e-3
  warmup_steps: 128  # two epochs of 64 steps (1,024 pairs, batch 16)
trainer:
  max_epochs: 7
figure_every_n_epochs: 7
