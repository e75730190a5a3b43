# python -m posenet_lab.train model=pyramid4 loss=photometric [experiment=...] [-m sweeps]
# Groups: data, model, loss, optimizer, scheduler, trainer, callbacks, logger, paths, hydra; experiment/debug/local on top.
defaults:
  - _self_
  - data: quick
  - model: icstn3
  - loss: photometric
  - optimizer: adam
  - scheduler: multistep
  - trainer: default
  - callbacks: default
  - logger: default
  - paths: default
  - hydra: default
  - experiment: default   # the laptop recipe (conf/experiment/default.yaml); paper rows name their own
  - hparams_search: null
  - debug: null
  - optional local: default

task_name: train
tags: [dev]
seed: 0
bidirectional: true        # every pair in both directions (the paper's augmentation)
figure_every_n_epochs: 5   # a pair with its errors before and after warping (paper Fig. 1)
ckpt_path: null            # resume from this checkpoint (continues the same global step)
init_from: null            # start from another run's weights (RUN_DIR or a .ckpt; a new step 0); weights the run lacks
                           # (e.g. model.uncertainty's head) keep their initial values and must lie under train_only
train_only: null           # train only the parameters under these names, e.g. [scale_head]: fit an uncertainty head
                           # on a trained network (python -m posenet_lab.train ... init_from=RUN_DIR train_only=[scale_head])
test: true                 # evaluate the best checkpoint on the test split after fitting
optimized_metric: val/epe_best  # what a sweeper (Optuna) minimises: the best checkpoint's val EPE (or any logged metric)
export: true               # export the best checkpoint to RUN_DIR/export (ONNX, torch.export, TorchScript)
keep_freed_memory: true    # glibc keeps freed memory for the next step: no page faults (posenet_lab/allocator.py)
space_to_depth: true       # strided first layers train as stride-1 convolutions of pixel_unshuffle'd input: faster on
                           # AVX2 CPUs (false may be faster on AVX-512); inference and export run the plain convolution
channels_last: false       # channels-last weights and activations, as GPU tensor cores prefer (gpu_paper sets it)
compile:                   # torch.compile of the training step's network and loss (posenet_lab/training/compiled.py);
  enabled: false           # does not pay on a 2-core CPU (docs/measurements.md); make gpu-check measures it on a GPU
  backend: inductor        # eager / aot_eager: the same graphs run as captured (no codegen)
  mode: null               # inductor's: null, reduce-overhead (CUDA graphs), max-autotune, max-autotune-no-cudagraphs
