# @package _global_
# Paper Table II row 4, average-pooling downsampling.
# python -m posenet_lab.train experiment=paper/table2_row4_avgpool
defaults:
  - override /data: paper
  - override /model: table2_row4
  - override /loss: supervised

tags: [paper, table2_row4_avgpool]
data:
  target: start
model:
  downsample: avgpool
