# Paper appendix (Networks with Shared Parameters), "All / original": Table I row 6 with every weight shared.
defaults:
  - table1_row6
  - _self_

name: icstn3_share_all
share: all
