# python -m posenet_lab.evaluate run=RUN_DIR data.root=DIR [backend=onnx] [baselines=[sift,orb]]
defaults:
  - methods: default     # run, ckpt, backend, baselines, equalize, max_matches, ransac, seed
  - _self_

data:
  root: ???              # one data set: a native (zarr) folder, or PoseNet_Planar folders
  format: native         # native | posenet_planar
  target: mid            # ground truth at the exposure start | mid
  name: null             # the data set's name under RUN_DIR/eval/ (default: the folder's parent/name)
  limit: null            # evaluate the first N pairs only
  skip_incomplete: false # posenet_planar: leave out pairs missing a file (default: refuse the folder, naming it)
attitude_noise_deg: 0.0  # Gaussian noise (std, degrees) on the IMU angles given to the network and baselines
prior: zero              # zero | truth: the translation input (truth + prior_noise: a prior-pose experiment)
prior_noise: 0.0         # std of the Gaussian noise added to a truth prior
window: 1000             # moving window of the inlier rejection (the paper: 1000; 500 for the sweeps)
batch_size: 32
plots: auto              # auto (on blur / disparity sweeps) | true | false
out: null                # default RUN_DIR/eval/<name>, or outputs/eval/<name> without a run

hydra:
  run:
    dir: outputs/hydra/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
