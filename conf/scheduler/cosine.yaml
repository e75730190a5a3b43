# Cosine annealing (Loshchilov & Hutter 2017) from optimizer.lr to eta_min over the whole run.
_target_: torch.optim.lr_scheduler.CosineAnnealingLR
_partial_: true
T_max: ${trainer.max_epochs}
eta_min: 0.0
interval: epoch
