# @package _global_
# Paper Table II row 3, bilinear downsampling (supervised, start labels).
# python -m posenet_lab.train experiment=paper/table2_row3
defaults:
  - override /data: paper
  - override /model: table2_row3
  - override /loss: supervised

tags: [paper, table2_row3]
data:
  target: start

