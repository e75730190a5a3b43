_target_: lightning.Trainer
default_root_dir: ${paths.output_dir}
max_epochs: 25
accelerator: auto
devices: 1
precision: 32-true       # bf16-mixed: bf16 autocast (convolutions in bf16, geometry stays float32);
                         # ${bf16_where_native:${.accelerator}}: bf16-mixed only where the device computes bf16
check_val_every_n_epoch: 1
log_every_n_steps: 10
deterministic: false
enable_progress_bar: true
max_steps: -1
limit_train_batches: null   # a fraction or a number of batches (smoke tests)
limit_val_batches: null
limit_test_batches: null
fast_dev_run: false
