# An existing native data set: root/train, root/val, root/test as written by python -m data_gen.generate.
defaults:
  - quick
  - _self_

root: ???
generate: null
num_pairs: null          # the preset's split sizes (data/quick.yaml sets the default data's)
cache: none              # loader workers read storage (data.cache=device holds every split in memory)
num_workers: 1
