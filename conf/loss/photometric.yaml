# Self-supervised, coarse to fine: the paper's Charbonnier of the photometric error over valid pixels, summed over
# the levels of a Gaussian pyramid of both images, so the loss keeps falling towards the truth from as far as the
# motion reaches (docs/self_supervised.md). loss=photometric_paper is the paper's exact form.
_target_: posenet_lab.losses.PhotometricLoss
weights: multistage   # multistage: [0.3, 0.7], [0.2, 0.3, 0.5], [0.1, 0.2, 0.3, 0.4]; endpoint: last block; or a list
alpha: 0.5
epsilon: 1.0e-9
levels: 5             # 1, 1/2, 1/4, 1/8, 1/16 of full resolution (1: the paper's loss)
level_weights: null   # one per level, full resolution first; null: 1 each
data_term: charbonnier  # or census (SMURF's soft census transform, census_patch x census_patch)
census_patch: 7
normalize: none      # none | zero: each pair's loss over its loss before the cascade (contrast-free)
pyramid: mean        # mean: 2 x 2 means per level; gaussian: kornia's 5 x 5 binomial pyramid (25x the time)
out_of_view: ignore  # ignore: out-of-view pixels leave the mean (the paper's); before: they keep the error they had before the cascade
# A curriculum: the coarsest level first, the finer ones joining over this many training pairs (0: all at once).
# With 5 levels and 3,072 pairs (3 epochs of the quickstart) every quickstart seed passes 0.5x zero's val EPE
# (docs/self_supervised.md).
fine_warmup_pairs: 3072
