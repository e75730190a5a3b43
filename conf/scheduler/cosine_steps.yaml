# Cosine annealing (Loshchilov & Hutter 2017) from optimizer.lr to eta_min, stepped every optimizer step over the
# whole run: its length (T_max) is the run's optimizer steps, known once the trainer has the data
# (trainer.max_steps if set, else max_epochs x the steps of an epoch), so it fits any batch size or data size.
_target_: torch.optim.lr_scheduler.CosineAnnealingLR
_partial_: true
eta_min: 0.0
interval: step
run_length: T_max   # the argument that receives the run's length
