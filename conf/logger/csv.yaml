csv:
  _target_: lightning.pytorch.loggers.CSVLogger
  save_dir: ${paths.output_dir}
  name: csv
  version: null   # version_N: a resumed run never overwrites earlier logs
