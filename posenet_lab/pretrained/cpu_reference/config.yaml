task_name: train
tags:
- cpu_reference
seed: 0
bidirectional: true
figure_every_n_epochs: 1
ckpt_path: null
init_from: outputs/runs/cpu_reference
train_only:
- scale_head
test: true
export: true
data:
  _target_: posenet_lab.data.PairDataModule
  root: ./outputs/data/cpu_reference
  format: native
  generate: paper
  target: mid
  batch_size: 16
  num_workers: 1
  pin_memory: false
  seed: 0
  generate_workers: null
  num_pairs:
    train: 20000
    val: 2000
    test: 2000
  augment: null
  augment_settings: null
  skip_incomplete: false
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
  uncertainty: gaussian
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
  _target_: posenet_lab.losses.SupervisedNLLLoss
  weights: multistage
  alpha: 0.5
  epsilon: 1.0e-09
  nll_weight: 0.01
  detach_t: true
optimizer:
  _target_: torch.optim.Adam
  _partial_: true
  lr: 0.005
  betas:
  - 0.9
  - 0.999
  weight_decay: 0.0
  warmup_steps: 0
scheduler:
  _target_: torch.optim.lr_scheduler.MultiStepLR
  _partial_: true
  milestones:
  - 6
  - 8
  gamma: 0.5
  interval: epoch
trainer:
  _target_: lightning.Trainer
  default_root_dir: /work/main/outputs/runs/cpu_reference_nll
  max_epochs: 2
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
callbacks:
  model_checkpoint:
    _target_: lightning.pytorch.callbacks.ModelCheckpoint
    dirpath: /work/main/outputs/runs/cpu_reference_nll/checkpoints
    filename: epoch_{epoch:03d}
    monitor: val/epe
    mode: min
    save_top_k: 1
    save_last: false
    auto_insert_metric_name: false
  last_checkpoint:
    _target_: lightning.pytorch.callbacks.ModelCheckpoint
    dirpath: /work/main/outputs/runs/cpu_reference_nll/checkpoints
    filename: last
    monitor: null
    save_top_k: 1
    every_n_epochs: 1
    enable_version_counter: false
  learning_rate_monitor:
    _target_: lightning.pytorch.callbacks.LearningRateMonitor
    logging_interval: epoch
  rich_progress_bar: null
logger:
  csv:
    _target_: lightning.pytorch.loggers.CSVLogger
    save_dir: /work/main/outputs/runs/cpu_reference_nll
    name: csv
    version: null
  tensorboard:
    _target_: lightning.pytorch.loggers.TensorBoardLogger
    save_dir: /work/main/outputs/runs/cpu_reference_nll/tensorboard
    name: null
    version: null
    default_hp_metric: false
paths:
  root_dir: .
  data_dir: ./outputs/data
  log_dir: ./outputs/train
  output_dir: /work/main/outputs/runs/cpu_reference_nll
