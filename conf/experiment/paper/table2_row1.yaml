# @package _global_
# Paper Table II row 1, bilinear downsampling (supervised, start labels).
# python -m posenet_lab.train experiment=paper/table2_row1
defaults:
  - override /data: paper
  - override /model: table2_row1
  - override /loss: supervised

tags: [paper, table2_row1]
data:
  target: start

