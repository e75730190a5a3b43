# @package _global_
# cpu_reference's quality in about half its time on 2 cores, measured as time to quality (MLPerf's rule: training
# stops at the first validation at or below cpu_reference's val EPE, 0.0177). Figures: docs/measurements.md.
# The same network, labels and 2,000 validation pairs as cpu_reference, with a recipe set for time to quality:
#   - 21,000 training pairs for up to 6 epochs: generating a pair costs less than training on it;
#   - loss=supervised_tails: Charbonnier below 0.05, squared beyond: the mean, not one mode, on ambiguous pairs;
#   - lr 1e-3 ramped over 4,000 pairs, cosine per step: level with or ahead of 5e-4 in float32; 2e-3 was behind;
#   - training pairs with adaptive render counts, every split held in memory (data.cache=device);
#   - float32 on every CPU, so every CPU runs the same arithmetic ('trainer.precision=${bf16_where_native:cpu}'
#     for bf16 where native);
#   - an exponential moving average of the weights validated every half epoch (callbacks/ema.yaml): it falls
#     steadily where the raw weights' val EPE moves by up to 5e-3;
#   - validation from the fourth epoch on (callbacks/validation_start.yaml): earlier ones never reach the target.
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
  # adaptive render counts for the training pairs only (faster to generate); val and test stay cpu_reference's
  generate_overrides: {train: [data_gen.blur.adaptive=true]}
callbacks:
  stop_at_target:
    stopping_threshold: 0.0177  # cpu_reference's val EPE
  validation_start:
    first_epoch: 3  # zero-based: validated at 3.5, 4, 4.5, ... epochs
optimizer:
  lr: 1.0e-3
  # 250 steps of 16 pairs; a larger batch needs a longer ramp in pairs (at 64 this one collapsed the network)
  warmup_pairs: 4000
trainer:
  max_epochs: 6
  val_check_interval: 0.5  # the average is validated every half epoch: the run stops at the first at or below 0.0177
  precision: 32-true  # every CPU runs the same arithmetic; bf16 is one setting away (above)
  enable_progress_bar: false
  log_every_n_steps: 50
figure_every_n_epochs: 6
