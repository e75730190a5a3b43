# Paper appendix (Networks with Shared Parameters), "All / wider": every weight shared, widths 64, 128, 128,
# 256, 256 (as the published code) for about the original's size.
defaults:
  - table1_row6
  - _self_

name: icstn3_share_all_wide
share: all
blocks:
  - kind: conv
    channels: [64, 128, 128, 256, 256]
    kernels: [7, 5, 3, 3, 3]
    strides: [4, 2, 2, 2, 2]
    repeat: 3
