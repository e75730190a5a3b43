# @package _global_
# cpu_reference's quality in about half its time on 2 cores (issue 14), measured as time to quality (MLPerf's rule:
# training stops at the first validation at or below cpu_reference's val EPE, 0.0177; callbacks/stop_at_target.yaml).
# On a 2-core AMD EPYC with AVX512-BF16 (2026-12-19): val EPE 0.0175 reached 32.8 min after the command, data
# generation included; cpu_reference, the same machine and evening: 0.0177 first reached after 67.8 min (0.48x;
# one run each, docs/measurements.md, "Training and evaluation"). With the warp's float32 geometry under bf16
# (2026-12-20, a slower spell of that machine: generation and epochs 25-45 % slower): 0.0159 at 38.9 min, test
# medians about half as large.
# Both in one later session, one after the other (2026-12-20): cpu_fast 0.0159 at 35.2 min, cpu_reference
# 0.0159 (its first at or below 0.0177) at 75.3 min: 0.47x, each run repeating its earlier curve to the digit.
# With the weight average validated every half epoch (below; a new session on 2026-12-20): 0.0161 at 26.9 min,
# at 4.5 epochs (cpu_reference not run again that session: 0.36x its 75.3 min of the session before). The next run
# (2026-12-21), after a change of float rounding in the warp's backward, had 0.0188 at 4.5 epochs and 0.0190 at 5:
# between runs the late val EPE varies by more than the margin to 0.0177 (docs/measurements.md). With that code,
# seeds 1 and 2 (2026-12-22) had 0.0187 and 0.0191 at 5 epochs, 0.0186 and 0.0184 at 6, all under bf16 autocast.
# In float32 (2026-12-22, an AVX2 CPU) seeds 0 and 2 passed 0.0177 at 4.5 epochs (0.0175 and 0.0166; 0.0157 and
# 0.0159 at 5): hence float32 below. Timed from fresh data roots on idle cores of that CPU (2026-12-22, a fourth
# session): 0.0175 at 4.5 epochs 35 min 5 s after the command, cpu_reference 0.0158 (its first at or below 0.0177,
# after 9 epochs) at 72 min 55 s: 0.48x, and 5 s over 35 min. Validated from the fourth epoch on (below; a fifth
# session, the same machine kind, a fresh root): the same 0.0175 at 4.5 epochs at 39 min 19 s, in an hour when every
# step took 15 % longer (0.327 s against 0.283 s). 1 % of the validation pairs (ambiguous periodic
# textures) holds about 80 % of val EPE's squared error (the error budget of posenet_lab.evaluate;
# val/epe_without_worst in the logs).
# The same network, labels and validation set as cpu_reference (the val split is generated from the same seed and
# size, so it is the same 2,000 pairs), with a recipe set for time to quality:
#   - 21,000 training pairs for up to 6 epochs (cpu_reference: 20,000 for 10): generating a pair costs less than
#     one training step on it does; with 18,000 pairs the same recipe ended at 0.0179 after 6 epochs, and at
#     10,000 pairs the largest errors grew again after epoch 6 (over-fitting);
#   - loss=supervised_tails: the paper's Charbonnier (a smooth L1) for errors below 0.05 and a squared error beyond.
#     val/epe is a mean of RMSEs, and 1 % of its pairs (gratings and bricks: periodic textures, whose motion is
#     ambiguous) make three quarters of its sum of squares: a squared error fits the mean there, an L1 one mode.
#     A squared error alone (loss.alpha=1) reached val/epe 0.0197 in 5 epochs but with 4x the median errors.
#     The same outliers make val/epe move by a few 1e-4 between late epochs (0.0175 then 0.0182 in the run above);
#   - lr 1e-3 ramped up over the first 4,000 pairs (250 steps) and annealed by a cosine per step over the 6 epochs.
#     In float32 (2026-12-22, an AVX2 CPU, one cached root) val EPE at 4, 4.5 and 5 epochs was 0.0181, 0.0166,
#     0.0159 (seed 2) and 0.0186, 0.0175, 0.0157 (seed 0) at 1e-3, against 0.0175, 0.0166, 0.0164 and 0.0198,
#     0.0193, 0.0189 at 5e-4 (cpu_reference's rate, this recipe's for one day on a comparison of float32 with bf16);
#     2e-3 was behind at every validation (0.0307 against 0.0246 at 3 epochs);
#   - the training pairs rendered with adaptive blur counts, held in memory with the validation and test sets;
#     the test split is generated when the test stage begins, after training;
#   - float32 on every CPU (until 2026-12-22: bf16 autocast where the CPU computes bf16 natively, AMX or
#     AVX512-BF16, 1.28x faster steps). With today's warp the three runs the notes put on an AVX512-BF16 CPU (bf16;
#     seeds 0, 1, 2, lr 1e-3) had val EPE 0.0187-0.0191 at 5 epochs, the float32 runs on an AVX2 CPU 0.0157 and
#     0.0159 (seeds 0 and 2, lr 1e-3); machine and precision change together there, so this is the better-supported
#     choice, not a proven one (docs/measurements.md, "a third session"). bf16 where it is native:
#     'trainer.precision=${bf16_where_native:cpu}';
#   - validated, checkpointed, tested and exported as an exponential moving average of the weights (decay 0.999
#     per step of 16 pairs, about the last 16,000 pairs at any batch size; callbacks/ema.yaml), every half epoch
#     (trainer.val_check_interval, about 8 s each). On one cached data root (2026-12-20) the average's val EPE per
#     half epoch from 3.5 epochs on was 0.0209, 0.0184, 0.0161, 0.0143 against the weights' own 0.0203, 0.0190,
#     0.0197, 0.0159: it falls steadily where the weights' moves by up to 5e-3, and it reaches 0.0177 at 4.5 epochs
#     instead of 5. A 5-epoch cosine with the average was behind (0.0201 at 4 epochs);
#   - validated from the fourth epoch on (callbacks/validation_start.yaml, a schedule fixed before the run, as MLPerf
#     Training's evaluation offsets): the six validations of the first three epochs cost about 10 s each, and the
#     runs in the notes had val EPE 0.0245 or more at 3 epochs. The weights and the validated average do not
#     depend on it (the same losses and val/epe to the digit with and without it, 40 steps on a cached root).
# All 6 epochs: callbacks=[no_progress,ema]; every half epoch validated: callbacks.validation_start.first_epoch=0.
defaults:
  - override /data: paper
  - override /model: table2_row6
  - override /loss: supervised_tails
  - override /scheduler: cosine_steps
  - override /callbacks: [no_progress, stop_at_target, ema, validation_start]

tags: [cpu_fast]
data:
  root: ${paths.data_dir}/cpu_fast
  target: mid
  num_workers: 0  # with cache=device the batches are drawn from memory; a loader process would only compete for a core
  cache: device   # every split held as uint8 tensors (21,000 training pairs: 3.0 GB)
  num_pairs: {train: 21000, val: 2000, test: 2000}
  # The training pairs with adaptive render counts (2.7x faster to generate; PSNR >= 49.8 dB against 100 renders,
  # python -m benchmarks.data_gen); validation and test keep the preset's 100 renders, so they stay cpu_reference's.
  generate_overrides: {train: [data_gen.blur.adaptive=true]}
callbacks:
  stop_at_target:
    stopping_threshold: 0.0177  # cpu_reference's val EPE
  validation_start:
    first_epoch: 3  # zero-based: validated at 3.5, 4, 4.5, ... epochs
optimizer:
  lr: 1.0e-3
  # 250 steps of 16 pairs. At a larger batch the same pairs are fewer steps of a higher rate: at data.batch_size=64
  # with optimizer.lr_scaling=sqrt, 63 steps up to 2e-3, which collapsed the network (val/t_spread 0.0009); 8,000
  # pairs (125 steps) trained, 37-61 % behind batch 16 per sample (docs/measurements.md, 2026-12-23)
  warmup_pairs: 4000
trainer:
  max_epochs: 6
  val_check_interval: 0.5  # the average is validated every half epoch: the run stops at the first at or below 0.0177
  precision: 32-true  # every CPU runs the same arithmetic; bf16 is one setting away (above)
  enable_progress_bar: false
  log_every_n_steps: 50
figure_every_n_epochs: 6
