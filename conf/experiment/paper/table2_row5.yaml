# @package _global_
# Paper Table II row 5: feature pyramid extractor (supervised, start labels).
# python -m posenet_lab.train experiment=paper/table2_row5
defaults:
  - override /data: paper
  - override /model: table2_row5
  - override /loss: supervised

tags: [paper, table2_row5]
data:
  target: start

