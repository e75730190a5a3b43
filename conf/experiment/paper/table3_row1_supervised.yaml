# @package _global_
# Paper Table III row 1, supervised: Table I row 6 on start-of-exposure labels.
# python -m posenet_lab.train experiment=paper/table3_row1_supervised
defaults:
  - override /data: paper
  - override /model: table1_row6
  - override /loss: supervised

tags: [paper, table3_row1_supervised]
data:
  target: start

