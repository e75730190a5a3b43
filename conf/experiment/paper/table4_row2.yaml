# @package _global_
# Paper Table IV row 2: the ResNet tilt head.
# python -m posenet_lab.train experiment=paper/table4_row2
defaults:
  - override /data: paper
  - override /model: table4_row2
  - override /loss: tilt

tags: [paper, table4_row2]
data:
  target: mid

