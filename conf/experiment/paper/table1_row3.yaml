# @package _global_
# Paper Table I row 3: supervised on start-of-exposure labels, multi-stage losses (the paper's protocol for Tables I, II).
# python -m posenet_lab.train experiment=paper/table1_row3
defaults:
  - override /data: paper
  - override /model: table1_row3
  - override /loss: supervised

tags: [paper, table1_row3]
data:
  target: start

