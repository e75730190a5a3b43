# @package _global_
# Paper Table I row 4, multi-stage losses (supervised, start-of-exposure labels).
# python -m posenet_lab.train experiment=paper/table1_row4
defaults:
  - override /data: paper
  - override /model: table1_row4
  - override /loss: supervised

tags: [paper, table1_row4]
data:
  target: start

