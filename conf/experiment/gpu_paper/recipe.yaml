# @package _global_
# What every gpu_paper/<row> adds to its paper/<row>: the paper's sample count (25 epochs of 82,172 pairs, both
# directions; the paper's halving after epochs 5, 10, 15 and 20, which counts samples, not steps) on one GPU, in
# fewer, larger steps. Not a run of its own: choose a row, e.g. experiment=gpu_paper/table2_row6.
#   - batch 256 (16x the paper's) with the learning rate scaled by the square root of the batch ratio (2e-4 -> 8e-4)
#     and ramped up over about the first epoch's pairs (320 steps at batch 256, and as many pairs at any other);
#   - the stored set held on the GPU as uint8 (data.cache=device: about 12 GB for 82k pairs), no loader workers;
#   - bf16 autocast for the convolutions (the geometry stays float32) on GPUs with bf16 arithmetic (compute
#     capability 8.0+), float32 on older ones (posenet_lab/precision.py); weights and activations channels-last.
# Unmeasured on a GPU so far; `make gpu-check` prints the rates to expect. Where the compiled step pays, add
# compile.enabled=true (and compile.mode=reduce-overhead for CUDA graphs).
channels_last: true   # the layout of cuDNN's tensor-core convolutions (as make gpu-check measures the rows)
data:
  batch_size: 256
  cache: device
  num_workers: 0
optimizer:
  lr_scaling: sqrt
  reference_batch_size: 16
  warmup_pairs: 81920  # about the first epoch (82,172 pairs): 320 steps of 256
trainer:
  accelerator: gpu
  precision: ${bf16_where_native:${.accelerator}}
  benchmark: true  # cuDNN picks the fastest algorithms once for the fixed input size
  log_every_n_steps: 50
