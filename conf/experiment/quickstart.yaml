# @package _global_
# What `make demo` runs: about 3.5 minutes on 2 CPU cores (data generation, test and export included), on the
# embedded data, visibly learning (final val EPE about half of predicting zero translation; see the README).
#
# The recipe is set for time to quality: a higher learning rate than the paper's 2e-4, ramped up over the first
# epoch (optimizer.warmup_steps) and annealed by a cosine schedule over 7 epochs (half the earlier 14).
# Measured, seeds 0/1/2 (val EPE / zero's): torch 2.13.0 0.500 / 0.463 / 0.460, torch 2.14.1 0.431 / 0.445 / 0.582;
# the last sat at zero's EPE for 3 epochs before it learned. That plateau is the failure the ramp is for and it
# still happens: at 2e-3, even with a ramp, training never leaves it, and the network is then dead (99.6 % zeros in
# the extractor's first level, a constant prediction): Adam's first steps shift the ReLU biases of these
# Xavier-initialised layers past their activations' small spread. At 6 epochs, seed 0, lr 5e-4 / 8e-4 / 1.2e-3 /
# 1.6e-3 with the ramp end at 0.50 / 0.51 / 0.48 / 0.53 of zero.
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
  warmup_steps: 64   # one epoch of 64 steps (1,024 pairs, batch 16)
trainer:
  max_epochs: 7
figure_every_n_epochs: 7
