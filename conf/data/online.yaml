# The paper's data with the training pairs rendered on the fly (posenet_lab/data/online.py): new pairs every epoch,
# deterministic for the seed and step; the first epoch's pairs are the stored train split's. Validation and test
# stay the stored sets of data=paper (generated into root on first use, shared with it).
# On a GPU: data.online.renderer=torch data.online.device=cuda data.num_workers=0 renders on the training device.
defaults:
  - paper
  - _self_

online:
  pairs_per_epoch: null   # pairs per epoch (null: data.num_pairs.train, else the preset's train size)
  renderer: cv2           # cv2 in the loader workers | torch (batched grid_sample) on online.device
  device: cpu
  overrides: []           # more generator settings, e.g. [data_gen.blur.adaptive=true] (adaptive render counts)
num_workers: null         # loader processes rendering the pairs (null: every usable core but one)
