# @package _global_
# Paper Table III row 3 (Table II 3(p)*): average pooling, mid-exposure labels.
# python -m posenet_lab.train experiment=paper/table3_row3_supervised
defaults:
  - override /data: paper
  - override /model: table2_row3
  - override /loss: supervised

tags: [paper, table3_row3_supervised]
data:
  target: mid
model:
  downsample: avgpool
