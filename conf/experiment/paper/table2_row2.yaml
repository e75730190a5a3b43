# @package _global_
# Paper Table II row 2, bilinear downsampling (supervised, start labels).
# python -m posenet_lab.train experiment=paper/table2_row2
defaults:
  - override /data: paper
  - override /model: table2_row2
  - override /loss: supervised

tags: [paper, table2_row2]
data:
  target: start

