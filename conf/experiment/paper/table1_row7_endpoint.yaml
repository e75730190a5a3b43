# @package _global_
# Paper Table I row 7, end-point loss (last block only), to compare with multi-stage.
# python -m posenet_lab.train experiment=paper/table1_row7_endpoint
defaults:
  - override /data: paper
  - override /model: table1_row7
  - override /loss: supervised_endpoint

tags: [paper, table1_row7_endpoint]
data:
  target: start

