# Self-supervised: mean Charbonnier of the photometric error over valid pixels, weighted over the blocks.
_target_: posenet_lab.losses.PhotometricLoss
weights: multistage   # multistage: [0.3, 0.7], [0.2, 0.3, 0.5], [0.1, 0.2, 0.3, 0.4]; endpoint: last block; or a list
alpha: 0.5
epsilon: 1.0e-9
