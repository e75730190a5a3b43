# @package _global_
# What `make demo` runs: about 3 minutes on 2 CPU cores (data generation, test and export included), on the
# embedded data, visibly learning: val EPE under half of predicting zero for seeds 0, 1, 2 (docs/measurements.md).
# A higher learning rate than the paper's 2e-4, ramped up over the first two epochs and annealed by a cosine over 7
# epochs. The ramp is what keeps a seed off the zero plateau: without it (or at 2e-3) Adam's first steps push the
# ReLU biases past their activations and the network dies into a constant prediction.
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
  cache: device   # the 1,280 pairs decoded once into memory (180 MB)
  num_workers: 0  # no loader worker competing for the 2 cores
  # adaptive render counts for the training pairs only (faster to generate); val and test keep the full counts
  generate_overrides: {train: [data_gen.blur.adaptive=true]}
optimizer:
  lr: 1.2e-3
  warmup_pairs: 2048  # two epochs of 1,024 pairs (128 steps of 16)
trainer:
  max_epochs: 7
figure_every_n_epochs: 7
