# photometric loss on the last block only (the paper's end-point loss).
defaults:
  - photometric
  - _self_

weights: endpoint
