root_dir: .
data_dir: ${paths.root_dir}/outputs/data       # generated data sets (cached by config)
log_dir: ${paths.root_dir}/outputs/train
output_dir: ${hydra:runtime.output_dir}          # RUN_DIR
