# @package _global_
# Paper Table I row 5, multi-stage losses (supervised, start-of-exposure labels).
# python -m posenet_lab.train experiment=paper/table1_row5
defaults:
  - override /data: paper
  - override /model: table1_row5
  - override /loss: supervised

tags: [paper, table1_row5]
data:
  target: start

