# @package _global_
# Paper Table III row 2 (Table I 6*), supervised on mid-exposure labels.
# python -m posenet_lab.train experiment=paper/table3_row2_supervised
defaults:
  - override /data: paper
  - override /model: table1_row6
  - override /loss: supervised

tags: [paper, table3_row2_supervised]
data:
  target: mid

