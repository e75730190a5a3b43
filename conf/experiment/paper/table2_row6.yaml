# @package _global_
# Paper Table II row 6: feature pyramid extractor (supervised, start labels).
# python -m posenet_lab.train experiment=paper/table2_row6
defaults:
  - override /data: paper
  - override /model: table2_row6
  - override /loss: supervised

tags: [paper, table2_row6]
data:
  target: start

