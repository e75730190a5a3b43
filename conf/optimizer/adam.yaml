# The paper: Adam, betas (0.9, 0.999), lr 2e-4 halved after epochs 5, 10, 15 and 20 (25 epochs).
lr: 2.0e-4
betas: [0.9, 0.999]
weight_decay: 0.0
milestones: [5, 10, 15, 20]
gamma: 0.5
