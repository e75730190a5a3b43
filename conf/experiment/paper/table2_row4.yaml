# @package _global_
# Paper Table II row 4, bilinear downsampling (supervised, start labels).
# python -m posenet_lab.train experiment=paper/table2_row4
defaults:
  - override /data: paper
  - override /model: table2_row4
  - override /loss: supervised

tags: [paper, table2_row4]
data:
  target: start

