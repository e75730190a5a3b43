# Friendly name for paper Table I row 2: one DenseNet style block.
defaults:
  - table1_row2
  - _self_

name: densenet1
