run:
  dir: ${paths.log_dir}/runs/${now:%Y-%m-%d_%H-%M-%S}
sweep:
  dir: ${paths.log_dir}/multiruns/${now:%Y-%m-%d_%H-%M-%S}
  subdir: ${hydra.job.num}
job:
  chdir: false
  config:
    override_dirname:
      exclude_keys: [experiment, seed, ckpt_path]
