# @package _global_
# What `make demo` runs: about 5 minutes on 2 CPU cores, on the embedded quick data, and visibly learning.
defaults:
  - override /data: quick
  - override /model: table1_row8
  - override /loss: supervised
  - override /callbacks: default

tags: [quickstart]
data:
  root: ${paths.data_dir}/quickstart
  target: mid
  num_pairs: {train: 512, val: 64, test: 64}
optimizer:
  lr: 1.0e-3
  milestones: [8, 12]
trainer:
  max_epochs: 15
figure_every_n_epochs: 5
