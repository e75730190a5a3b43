# PoseNet_Planar folders (the paper's published layout): root/train, root/val, root/test with <group>/<name>-img_1.png ...
defaults:
  - quick
  - _self_

root: ???
format: posenet_planar
generate: null
num_pairs: null          # the preset's split sizes (data/quick.yaml sets the default data's)
cache: none              # loader workers read storage (data.cache=device holds every split in memory)
num_workers: 1
