# Supervised: mean Charbonnier of the translation error against the data's labels (data.target: start | mid).
_target_: posenet_lab.losses.SupervisedLoss
weights: multistage
alpha: 0.5
epsilon: 1.0e-9
