# The tilt head (model=table4_row1 | table4_row2): mean Charbonnier of the roll and pitch errors.
_target_: posenet_lab.losses.TiltLoss
weights: endpoint
alpha: 0.5
epsilon: 1.0e-9
