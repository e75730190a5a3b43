# The paper: Adam, betas (0.9, 0.999), lr 2e-4 (halved after epochs 5, 10, 15 and 20 by scheduler=multistep).
# Any torch.optim class works the same way: _partial_ leaves the parameters to the LightningModule.
_target_: torch.optim.Adam
_partial_: true
lr: 2.0e-4
betas: [0.9, 0.999]
weight_decay: 0.0
fused: null        # true: torch's one-kernel update (faster, other rounding); null: torch's choice (foreach)
warmup_steps: 0    # linear warm-up of the learning rate over the first N optimizer steps (0: none)
warmup_pairs: 0    # or over the first N training pairs: ceil(N / global batch) steps, the same data at any batch
lr_scaling: none          # lr is for a global batch of reference_batch_size; at another: linear | sqrt | none
reference_batch_size: 16  # the paper's batch
