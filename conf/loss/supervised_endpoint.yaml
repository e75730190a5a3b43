# supervised loss on the last block only (the paper's end-point loss).
defaults:
  - supervised
  - _self_

weights: endpoint
