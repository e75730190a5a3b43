# @package _global_
# Paper Table III row 4 (Table II 4(i)*), self-supervised.
# python -m posenet_lab.train experiment=paper/table3_row4_selfsup
defaults:
  - override /data: paper
  - override /model: table2_row4
  - override /loss: photometric_paper

tags: [paper, table3_row4_selfsup]
data:
  target: mid

