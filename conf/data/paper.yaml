# The paper's data set from the generator (82,172 / 9,948 / 30,565 pairs; about 20 min per 100k pairs on 2 cores).
defaults:
  - quick
  - _self_

root: ${paths.data_dir}/paper
generate: paper
num_workers: 4
num_pairs: null          # the preset's split sizes (data/quick.yaml sets the default data's)
cache: none              # 82,172 training pairs are 11.8 GB in memory: data.cache=device where it fits
