# Friendly name for paper Table II row 4: four image-pyramid levels.
defaults:
  - table2_row4
  - _self_

name: pyramid4
