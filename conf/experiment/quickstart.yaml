# @package _global_
# What `make demo` runs: about 5 minutes on 2 CPU cores (data generation included), on the embedded data, and
# visibly learning (final val EPE well under half of predicting zero translation; see the README).
defaults:
  - override /data: quick
  - override /model: table2_row6
  - override /loss: supervised

tags: [quickstart]
data:
  root: ${paths.data_dir}/quickstart
  target: mid
  num_pairs: {train: 1024, val: 128, test: 128}
optimizer:
  lr: 1.0e-3
scheduler:
  milestones: [8, 11]
trainer:
  max_epochs: 14
figure_every_n_epochs: 5
