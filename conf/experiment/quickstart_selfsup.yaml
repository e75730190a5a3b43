# @package _global_
# The quickstart without labels: its data, network and minutes, trained with the coarse-to-fine photometric loss
# (loss=photometric). The same as `experiment=quickstart loss=photometric`; figures in
# docs/measurements.md.
defaults:
  - quickstart
  - override /loss: photometric

tags: [quickstart, selfsup]
