# @package _global_
# Paper Table IV row 1: the DenseNet tilt head, supervised by camera 1's roll and pitch.
# python -m posenet_lab.train experiment=paper/table4_row1
defaults:
  - override /data: paper
  - override /model: table4_row1
  - override /loss: tilt

tags: [paper, table4_row1]
data:
  target: mid

