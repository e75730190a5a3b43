# Self-supervised with a predicted uncertainty: the photometric loss for t, and for the scale the NLL of a frozen
# teacher network's translation (loss.teacher=RUN_DIR), the "self-teaching" of Poggi et al., "On the uncertainty of
# self-supervised monocular depth estimation" (CVPR 2020): no label needed. posenet_lab/losses/nll.py.
_target_: posenet_lab.losses.PhotometricNLLLoss
weights: multistage
alpha: 0.5
epsilon: 1.0e-9
teacher: null          # RUN_DIR of a trained network (e.g. one trained with loss=photometric)
teacher_ckpt: best
nll_weight: 0.01
detach_t: true
