# Friendly name for paper Table II row 6: feature pyramid extractor with three blocks.
defaults:
  - table2_row6
  - _self_

name: fpe3
