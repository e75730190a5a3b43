# Small and fast, for the demo and the tests: the paper's envelope, fewer pairs.
defaults:
  - paper
  - _self_

name: quick
split_sizes: {train: 256, val: 64, test: 64}
