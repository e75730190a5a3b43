# @package _global_
# Paper Table III row 2 (Table I 6*), self-supervised; validated on mid-exposure labels.
# python -m posenet_lab.train experiment=paper/table3_row2_selfsup
defaults:
  - override /data: paper
  - override /model: table1_row6
  - override /loss: photometric_paper

tags: [paper, table3_row2_selfsup]
data:
  target: mid

