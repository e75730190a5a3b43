# @package _global_
# Paper Table III row 1, self-supervised (photometric): Table I row 6.
# python -m posenet_lab.train experiment=paper/table3_row1_selfsup
defaults:
  - override /data: paper
  - override /model: table1_row6
  - override /loss: photometric_paper

tags: [paper, table3_row1_selfsup]
data:
  target: start

