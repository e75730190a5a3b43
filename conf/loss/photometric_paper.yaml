# The paper's self-supervised loss exactly: mean Charbonnier of the photometric error over valid pixels, at full
# resolution, weighted over the blocks. The loss of every experiment=paper/* self-supervised row.
_target_: posenet_lab.losses.PhotometricLoss
weights: multistage   # multistage: [0.3, 0.7], [0.2, 0.3, 0.5], [0.1, 0.2, 0.3, 0.4]; endpoint: last block; or a list
alpha: 0.5
epsilon: 1.0e-9
levels: 1
data_term: charbonnier
out_of_view: ignore   # the paper's: a pixel sampled outside image 2 leaves the mean
normalize: none
pyramid: mean
