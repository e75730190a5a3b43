# Friendly name for paper Table I row 6: three plain ICSTN blocks, 5 conv / 7,5 / 4,2.
defaults:
  - table1_row6
  - _self_

name: icstn3
