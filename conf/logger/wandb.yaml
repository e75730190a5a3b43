# The default loggers plus Weights & Biases. Offline (sync later with `wandb sync RUN_DIR/wandb/offline-run-*`)
# unless an API key is configured; the Hydra config is the run's config, the sweep folder its group.
defaults:
  - default

wandb:
  _target_: posenet_lab.training.loggers.wandb_logger
  save_dir: ${paths.output_dir}
  project: posenet_lab
  name: ${task_name}-${hydra:job.override_dirname}
  group: ${hydra:sweep.dir}
  tags: ${tags}
  offline: null           # null: offline when no API key is configured
