# @package _global_
# Paper Table I row 1: supervised on start-of-exposure labels, multi-stage losses (the paper's protocol for Tables I, II).
# python -m posenet_lab.train experiment=paper/table1_row1
defaults:
  - override /data: paper
  - override /model: table1_row1
  - override /loss: supervised

tags: [paper, table1_row1]
data:
  target: start

