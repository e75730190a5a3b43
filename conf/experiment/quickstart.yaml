# @package _global_
# What `make demo` runs: about 3 minutes on 2 CPU cores (data generation, test and export included: 2 min 38 s on an
# Intel machine with AMX, 3 min 25 s on an AMD EPYC with AVX2 only), on the embedded data, visibly learning (final
# val EPE under half of predicting zero translation; see the README). With the training pairs' adaptive render
# counts (2026-12-22, the AMD EPYC with AVX2, idle cores, from a fresh data root): the trained network 2 min 51 s
# after the command, 3 min 13 s in all (the test split, the test and the export after it), under torch 2.13.0 and
# 2.14.1 alike; val EPE over zero's, seeds 0/1/2: 0.423 / 0.481 / 0.398, the same to the digit under both. An hour
# later, in a slower hour of the same machine, a fresh clone's `make demo` had the same network about 3 min 38 s
# after the command.
#
# The recipe is set for time to quality: a higher learning rate than the paper's 2e-4, ramped up over the first two
# epochs (optimizer.warmup_pairs) and annealed by a cosine schedule over 7 epochs (half the earlier 14).
# Measured, seeds 0/1/2 (val EPE / zero's), Intel machine: torch 2.13.0 0.406 / 0.433 / 0.443, torch 2.14.1
# 0.427 / 0.514 / 0.433; AMD machine, with the faster step (space-to-depth, planar sampling grid): 0.422 / 0.434 /
# 0.418 under both torch 2.13.0 and 2.14.1; AMD machine with AVX-512 and AVX512-BF16 (float32 here too): 0.428 / 0.463 /
# 0.427 under both.
# With a one-epoch ramp (64 steps) they were 0.500 / 0.463 / 0.460 and 0.431 / 0.445 / 0.582, the last after 3
# epochs at zero's EPE. That plateau is the failure the ramp is for: at 2e-3, even with a ramp, training never
# leaves it, and the network is then dead (99.6 % zeros in the extractor's first level, a constant prediction):
# Adam's first steps shift the ReLU biases of these Xavier-initialised layers past their activations' small spread.
# At 6 epochs, seed 0, lr 5e-4 / 8e-4 / 1.2e-3 / 1.6e-3 with a 64-step ramp end at 0.50 / 0.51 / 0.48 / 0.53 of zero.
defaults:
  - override /data: quick
  - override /model: table2_row6
  - override /loss: supervised
  - override /scheduler: cosine

tags: [quickstart]
data:
  root: ${paths.data_dir}/quickstart
  target: mid
  num_pairs: {train: 1024, val: 128, test: 128}
  cache: device   # the 1,280 pairs decoded once into memory (180 MB), no loader worker competing for the 2 cores:
  num_workers: 0  # 149 s against 170 s for the same 7 epochs, the same val/epe (2-core AMD EPYC)
  # The training pairs with adaptive render counts (as cpu_fast's): 19-22 s for the 1,024 against 29 s with the
  # full counts; the validation and test pairs keep the preset's full render counts.
  generate_overrides: {train: [data_gen.blur.adaptive=true]}
optimizer:
  lr: 1.2e-3
  warmup_pairs: 2048  # two epochs of 1,024 pairs (128 steps of 16)
trainer:
  max_epochs: 7
figure_every_n_epochs: 7
