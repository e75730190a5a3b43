# Every GPU (or 2 CPU processes) of this machine with DistributedDataParallel.
defaults:
  - default

strategy: ddp
accelerator: auto
devices: auto
sync_batchnorm: false
use_distributed_sampler: true
