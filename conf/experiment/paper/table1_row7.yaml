# @package _global_
# Paper Table I row 7, multi-stage losses (supervised, start-of-exposure labels).
# python -m posenet_lab.train experiment=paper/table1_row7
defaults:
  - override /data: paper
  - override /model: table1_row7
  - override /loss: supervised

tags: [paper, table1_row7]
data:
  target: start

