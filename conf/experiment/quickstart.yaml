# @package _global_
# What `make demo` runs: under 3 minutes on 2 CPU cores (data generation, test and export included), on the
# embedded data, and visibly learning (final val EPE under half of predicting zero translation, for every seed
# tried under two torch versions; see the README).
#
# The recipe is set for time to quality: a higher learning rate than the paper's 2e-4, ramped up over the first
# epoch (optimizer.warmup_steps) and annealed by a cosine schedule over 7 epochs. Without the ramp, or at 2e-3,
# Adam's first steps shift the ReLU biases of these Xavier-initialised networks by more than their activations'
# spread and most units die (99.6 % zeros in the extractor's first level, measured): the network then predicts a
# constant and sits at zero's EPE, which the earlier recipe (1e-3 from the first step, 14 epochs) did for several
# epochs under some seeds and torch versions. Measured: 2e-3 + 32 warm-up steps stays at zero for 6 epochs;
# 5e-4 / 8e-4 / 1.2e-3 / 1.6e-3 with the ramp end 6 epochs at 0.50 / 0.51 / 0.48 / 0.53 of zero (seed 0).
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
