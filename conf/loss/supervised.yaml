# Supervised: mean Charbonnier of the translation error against the data's labels (data.target: start | mid).
name: supervised
weights: multistage
alpha: 0.5
epsilon: 1.0e-9
