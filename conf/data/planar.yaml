# PoseNet_Planar folders (the paper's published layout): root/train, root/val, root/test with <group>/<name>-img_1.png ...
defaults:
  - quick
  - _self_

root: ???
format: posenet_planar
generate: null
