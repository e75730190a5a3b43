# python -m posenet_lab.evaluate run=RUN_DIR data.root=DIR [backend=onnx] [baselines=[sift,orb]]
run: null                # a training run (RUN_DIR); null evaluates the baselines alone
ckpt: best               # best | last | calibrated (posenet_lab.calibrate) | a checkpoint path
backend: torch           # torch (eager) | onnx (ONNX Runtime) | torch_export (a torch.export program) | inductor
                         # (torch.compile, weights frozen in: the fastest at batch 1 on a CPU, python -m
                         # benchmarks.models; compiles once per batch size, 20-45 s there, with a C++ compiler)
data:
  root: ???              # one data set: a native (zarr) folder, or PoseNet_Planar folders
  format: native         # native | posenet_planar
  target: mid            # ground truth at the exposure start | mid
  name: null             # the data set's name under RUN_DIR/eval/ (default: the folder's parent/name)
  limit: null            # evaluate the first N pairs only
  skip_incomplete: false # posenet_planar: leave out pairs missing a file (default: refuse the folder, naming it)
baselines: []            # any of sift, orb, akaze (where OpenCV has it), fast, fast_klt; zero is always reported
equalize: false          # histogram-equalise the images for the baselines
max_matches: 50          # uniformly spread matches kept per pair (the paper: 50)
ransac: {threshold_px: 2.0, iterations: 200}
attitude_noise_deg: 0.0  # Gaussian noise (std, degrees) on the IMU angles given to the network and baselines
prior: zero              # zero | truth: the translation input (truth + prior_noise: a prior-pose experiment)
prior_noise: 0.0         # std of the Gaussian noise added to a truth prior
window: 1000             # moving window of the inlier rejection (the paper: 1000; 500 for the sweeps)
batch_size: 32
plots: auto              # auto (on blur / disparity sweeps) | true | false
out: null                # default RUN_DIR/eval/<name>, or outputs/eval/<name> without a run
seed: 0

hydra:
  run:
    dir: outputs/hydra/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
