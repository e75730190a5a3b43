task_name: train
tags:
- cpu_fast
- selfsup
seed: 0
bidirectional: true
figure_every_n_epochs: 6
ckpt_path: null
init_from: null
train_only: null
test: true
export: true
keep_freed_memory: true
space_to_depth: true
channels_last: false
compile:
  enabled: false
  backend: inductor
  mode: null
data:
  _target_: posenet_lab.data.PairDataModule
  root: ./outputs/data/cpu_fast
  format: native
  generate: paper
  target: mid
  batch_size: 16
  num_workers: 0
  pin_memory: false
  seed: 0
  generate_workers: null
  num_pairs:
    train: 21000
    val: 2000
    test: 2000
  generate_overrides:
    train:
    - data_gen.blur.adaptive=true
  augment: null
  augment_settings: null
  skip_incomplete: false
  cache: device
  online: null
model:
  _target_: posenet_lab.models.PoseNet
  _convert_: all
  name: table2_row6
  image_size:
  - 224
  - 320
  downsample: bilinear
  share: none
  intrinsics: null
  uncertainty: none
  extractor:
    channels:
    - 16
    - 32
    - 64
    kernels:
    - 7
    - 5
    - 3
    strides:
    - 4
    - 2
    - 2
  blocks:
  - kind: conv
    level: 3
    channels:
    - 128
    - 256
    kernels:
    - 3
    - 3
    strides:
    - 2
    - 2
  - kind: conv
    level: 2
    channels:
    - 64
    - 128
    - 256
    kernels:
    - 3
    - 3
    - 3
    strides:
    - 2
    - 2
    - 2
  - kind: conv
    level: 1
    channels:
    - 32
    - 64
    - 128
    - 256
    kernels:
    - 5
    - 3
    - 3
    - 3
    strides:
    - 2
    - 2
    - 2
    - 2
loss:
  _target_: posenet_lab.losses.PhotometricLoss
  weights: multistage
  alpha: 0.5
  epsilon: 1.0e-09
  levels: 4
  level_weights: null
  data_term: charbonnier
  census_patch: 7
  normalize: none
  pyramid: mean
  out_of_view: ignore
optimizer:
  _target_: torch.optim.Adam
  _partial_: true
  lr: 0.001
  betas:
  - 0.9
  - 0.999
  weight_decay: 0.0
  fused: null
  warmup_steps: 0
  warmup_pairs: 4000
  lr_scaling: none
  reference_batch_size: 16
scheduler:
  _target_: torch.optim.lr_scheduler.CosineAnnealingLR
  _partial_: true
  eta_min: 0.0
  interval: step
  run_length: T_max
trainer:
  _target_: lightning.Trainer
  default_root_dir: /work/main/outputs/train/runs/2026-12-24_01-48-50
  max_epochs: 6
  accelerator: auto
  devices: 1
  precision: 32-true
  check_val_every_n_epoch: 1
  log_every_n_steps: 50
  deterministic: false
  enable_progress_bar: false
  max_steps: -1
  limit_train_batches: null
  limit_val_batches: null
  limit_test_batches: null
  fast_dev_run: false
  val_check_interval: 0.5
callbacks:
  model_checkpoint:
    _target_: lightning.pytorch.callbacks.ModelCheckpoint
    dirpath: /work/main/outputs/train/runs/2026-12-24_01-48-50/checkpoints
    filename: epoch_{epoch:03d}
    monitor: val/epe
    mode: min
    save_top_k: 1
    save_last: false
    auto_insert_metric_name: false
    save_on_train_epoch_end: false
  last_checkpoint:
    _target_: lightning.pytorch.callbacks.ModelCheckpoint
    dirpath: /work/main/outputs/train/runs/2026-12-24_01-48-50/checkpoints
    filename: last
    monitor: null
    save_top_k: 1
    every_n_epochs: 1
    enable_version_counter: false
    save_on_train_epoch_end: true
  learning_rate_monitor:
    _target_: lightning.pytorch.callbacks.LearningRateMonitor
    logging_interval: epoch
  rich_progress_bar: null
  stop_at_target:
    _target_: lightning.pytorch.callbacks.EarlyStopping
    monitor: val/epe
    mode: min
    stopping_threshold: 0.0177
    patience: 1000000
    verbose: true
    check_on_train_epoch_end: false
  ema:
    _target_: posenet_lab.training.averaging.EMAWeightAveraging
    decay: 0.999
    update_every_n_steps: 1
    update_starting_at_step: null
    reference_batch_size: 16
  validation_start:
    _target_: posenet_lab.training.validation_start.ValidationStart
    first_epoch: 3
    max_epochs: 6
logger:
  csv:
    _target_: lightning.pytorch.loggers.CSVLogger
    save_dir: /work/main/outputs/train/runs/2026-12-24_01-48-50
    name: csv
    version: null
  tensorboard:
    _target_: lightning.pytorch.loggers.TensorBoardLogger
    save_dir: /work/main/outputs/train/runs/2026-12-24_01-48-50/tensorboard
    name: null
    version: null
    default_hp_metric: false
paths:
  root_dir: .
  data_dir: ./outputs/data
  log_dir: ./outputs/train
  output_dir: /work/main/outputs/train/runs/2026-12-24_01-48-50
