# @package _global_
# Paper Table II row 1, average-pooling downsampling.
# python -m posenet_lab.train experiment=paper/table2_row1_avgpool
defaults:
  - override /data: paper
  - override /model: table2_row1
  - override /loss: supervised

tags: [paper, table2_row1_avgpool]
data:
  target: start
model:
  downsample: avgpool
