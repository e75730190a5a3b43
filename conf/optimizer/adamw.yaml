# AdamW (Loshchilov & Hutter 2019): Adam with decoupled weight decay.
_target_: torch.optim.AdamW
_partial_: true
lr: 2.0e-4
betas: [0.9, 0.999]
weight_decay: 0.01
