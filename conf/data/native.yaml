# An existing native data set: root/train, root/val, root/test as written by python -m data_gen.generate.
defaults:
  - quick
  - _self_

root: ???
generate: null
