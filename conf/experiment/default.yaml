# @package _global_
# The recipe of a run that names no experiment: `python -m posenet_lab.train model=pyramid4 loss=photometric`
# trains in minutes on a laptop's CPU and learns (docs/training.md). The paper's own protocol
# (Adam at 2e-4, halved after epochs 5, 10, 15, 20 of 25) is that of every experiment=paper/* row, which replaces
# this one, as does any other experiment=...
defaults:
  - override /scheduler: cosine

optimizer:
  lr: 1.0e-3
  warmup_pairs: 2048   # two epochs of the default data's 1,024 training pairs
trainer:
  max_epochs: 16
