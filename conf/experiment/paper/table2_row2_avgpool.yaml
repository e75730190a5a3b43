# @package _global_
# Paper Table II row 2, average-pooling downsampling.
# python -m posenet_lab.train experiment=paper/table2_row2_avgpool
defaults:
  - override /data: paper
  - override /model: table2_row2
  - override /loss: supervised

tags: [paper, table2_row2_avgpool]
data:
  target: start
model:
  downsample: avgpool
