# Paper appendix (Networks with Shared Parameters), "FC": Table I row 6 sharing the fully connected layer.
defaults:
  - table1_row6
  - _self_

name: icstn3_share_fc
share: fc
