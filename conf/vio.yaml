# python -m posenet_lab.vio run=RUN_DIR sequence=DIR [measurement=network|sift|none] [baselines=[none,sift]] [vio.*=...]
#
# The CNN-based VIO of the paper: an EKF over the body velocity and height with the linear drag model, propagated
# by the IMU, updated by the accelerometer (drag), the range finder and a vision translation whose prior is the
# filter's own prediction (Eq. 2). Writes RUN_DIR/vio/<sequence>/ (or out=): metrics.json, <estimator>.tum,
# <estimator>_states.csv, ground_truth.tum, velocity.png, trajectory.png. Bad settings fail before any work.
defaults:
  - vio: default
  - _self_

run: null                # a training run (RUN_DIR) for measurement=network
ckpt: best               # best | last | calibrated (posenet_lab.calibrate) | a checkpoint path
sequence: ???            # a flight: a EuRoC / UZH-FPV folder or a ROS bag (posenet_lab.sequences), with IMU and range
sequence_format: auto
sequence_settings: {}
measurement: network     # the vision measurement fused: network | sift | none (IMU and range finder alone)
baselines: [none, sift]  # more estimators in the same run, on the same frames and attitude
attitude: madgwick       # the attitude filter (posenet_lab.flight.attitude): madgwick | truth
attitude_settings: {}
frames: {start: 0, stop: null}   # which frames (indices) the VIO runs over
equalize: false          # sift: histogram-equalise the frames first
max_matches: 50
ransac: {threshold_px: 2.0, iterations: 200}
seed: 0
plots: true
progress: true
out: null                # default RUN_DIR/vio/<sequence>, or outputs/vio/<sequence> without a run


hydra:
  run:
    dir: outputs/hydra/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
