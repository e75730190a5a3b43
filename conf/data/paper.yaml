# The paper's data set from the generator (82,172 / 9,948 / 30,565 pairs; about 20 min per 100k pairs on 2 cores).
defaults:
  - quick
  - _self_

root: ${paths.data_dir}/paper
generate: paper
num_workers: 4
