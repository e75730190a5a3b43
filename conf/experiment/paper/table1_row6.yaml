# @package _global_
# Paper Table I row 6: supervised on start-of-exposure labels, multi-stage losses (the paper's protocol for Tables I, II).
# python -m posenet_lab.train experiment=paper/table1_row6
defaults:
  - override /data: paper
  - override /model: table1_row6
  - override /loss: supervised

tags: [paper, table1_row6]
data:
  target: start

