# Supervised with a predicted uncertainty (model.uncertainty=gaussian|laplace): the supervised Charbonnier for t, plus
# nll_weight x the negative log-likelihood of the label under the predicted per-axis scale. detach_t: the likelihood
# does not move t (the head learns the size of the errors without costing accuracy). posenet_lab/losses/nll.py.
_target_: posenet_lab.losses.SupervisedNLLLoss
weights: multistage
alpha: 0.5
epsilon: 1.0e-9
nll_weight: 0.01
detach_t: true
