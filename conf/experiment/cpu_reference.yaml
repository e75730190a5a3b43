# @package _global_
# The largest run that fits about one hour on the 2-core development machine (generation included):
# 20,000 / 2,000 / 2,000 pairs of the paper's envelope, the paper's best feature-pyramid network (Table II
# row 6), supervised on mid-exposure labels, 10 epochs with a shortened schedule. Figures: docs/measurements.md.
defaults:
  - override /data: paper
  - override /model: table2_row6
  - override /loss: supervised
  - override /callbacks: no_progress

tags: [cpu_reference]
data:
  root: ${paths.data_dir}/cpu_reference
  target: mid
  num_workers: 1
  num_pairs: {train: 20000, val: 2000, test: 2000}
optimizer:
  lr: 5.0e-4
scheduler:
  milestones: [6, 8]
trainer:
  max_epochs: 10
  enable_progress_bar: false
  log_every_n_steps: 50
figure_every_n_epochs: 1
