task_name: train
tags:
- dev
seed: 0
bidirectional: true
figure_every_n_epochs: 5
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
  root: ./outputs/data/quick
  format: native
  generate: quick
  target: mid
  batch_size: 16
  num_workers: 0
  pin_memory: false
  seed: 0
  generate_workers: null
  num_pairs:
    train: 1024
    val: 128
    test: 128
  generate_overrides: null
  augment: null
  augment_settings: null
  skip_incomplete: false
  cache: device
  online: null
model:
  _target_: posenet_lab.models.PoseNet
  _convert_: all
  name: pyramid4
  image_size:
  - 224
  - 320
  downsample: bilinear
  share: none
  extractor: null
  intrinsics: null
  uncertainty: none
  blocks:
  - kind: conv
    scale: 8
    channels:
    - 64
    - 128
    kernels:
    - 7
    - 5
    strides:
    - 2
    - 2
  - kind: conv
    scale: 4
    channels:
    - 64
    - 128
    kernels:
    - 7
    - 5
    strides:
    - 4
    - 2
  - kind: conv
    scale: 2
    channels:
    - 32
    - 128
    - 256
    kernels:
    - 7
    - 5
    - 3
    strides:
    - 4
    - 2
    - 2
  - kind: conv
    scale: 1
    channels:
    - 32
    - 128
    - 256
    kernels:
    - 7
    - 5
    - 3
    strides:
    - 4
    - 4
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
  warmup_pairs: 2048
  lr_scaling: none
  reference_batch_size: 16
scheduler:
  _target_: torch.optim.lr_scheduler.CosineAnnealingLR
  _partial_: true
  T_max: 16
  eta_min: 0.0
  interval: epoch
trainer:
  _target_: lightning.Trainer
  default_root_dir: /tmp/runs/card16
  max_epochs: 16
  accelerator: auto
  devices: 1
  precision: 32-true
  check_val_every_n_epoch: 1
  log_every_n_steps: 10
  deterministic: false
  enable_progress_bar: true
  max_steps: -1
  limit_train_batches: null
  limit_val_batches: null
  limit_test_batches: null
  fast_dev_run: false
callbacks:
  model_checkpoint:
    _target_: lightning.pytorch.callbacks.ModelCheckpoint
    dirpath: /tmp/runs/card16/checkpoints
    filename: epoch_{epoch:03d}
    monitor: val/epe
    mode: min
    save_top_k: 1
    save_last: false
    auto_insert_metric_name: false
    save_on_train_epoch_end: false
  last_checkpoint:
    _target_: lightning.pytorch.callbacks.ModelCheckpoint
    dirpath: /tmp/runs/card16/checkpoints
    filename: last
    monitor: null
    save_top_k: 1
    every_n_epochs: 1
    enable_version_counter: false
    save_on_train_epoch_end: true
  learning_rate_monitor:
    _target_: lightning.pytorch.callbacks.LearningRateMonitor
    logging_interval: epoch
  rich_progress_bar:
    _target_: lightning.pytorch.callbacks.RichProgressBar
logger:
  csv:
    _target_: lightning.pytorch.loggers.CSVLogger
    save_dir: /tmp/runs/card16
    name: csv
    version: null
  tensorboard:
    _target_: lightning.pytorch.loggers.TensorBoardLogger
    save_dir: /tmp/runs/card16/tensorboard
    name: null
    version: null
    default_hp_metric: false
paths:
  root_dir: .
  data_dir: ./outputs/data
  log_dir: ./outputs/train
  output_dir: /tmp/runs/card16
