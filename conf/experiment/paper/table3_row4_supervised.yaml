# @package _global_
# Paper Table III row 4 (Table II 4(i)*): bilinear, mid-exposure labels.
# python -m posenet_lab.train experiment=paper/table3_row4_supervised
defaults:
  - override /data: paper
  - override /model: table2_row4
  - override /loss: supervised

tags: [paper, table3_row4_supervised]
data:
  target: mid

