# @package _global_
# Paper Table III row 3 (Table II 3(p)*), self-supervised.
# python -m posenet_lab.train experiment=paper/table3_row3_selfsup
defaults:
  - override /data: paper
  - override /model: table2_row3
  - override /loss: photometric_paper

tags: [paper, table3_row3_selfsup]
data:
  target: mid
model:
  downsample: avgpool
