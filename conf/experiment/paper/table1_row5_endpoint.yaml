# @package _global_
# Paper Table I row 5, end-point loss (last block only), to compare with multi-stage.
# python -m posenet_lab.train experiment=paper/table1_row5_endpoint
defaults:
  - override /data: paper
  - override /model: table1_row5
  - override /loss: supervised_endpoint

tags: [paper, table1_row5_endpoint]
data:
  target: start

