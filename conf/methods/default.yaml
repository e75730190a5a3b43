# @package _global_
# The settings every method is built from (posenet_lab.methods.MethodSettings), shared by evaluate, fly and vio.
run: null                # a training run (RUN_DIR, or pretrained/<name>) for the network; null: no network
ckpt: best               # best | last | calibrated (posenet_lab.calibrate) | a checkpoint path
backend: torch           # torch | torchscript | onnx | torch_export | inductor (compiles per batch size)
baselines: []            # more methods: sift, orb, fast, fast_klt, shi_tomasi_klt, akaze (where OpenCV has it), oracle
equalize: false          # histogram-equalise the frames for the feature methods (the paper's "SIFT eq.")
max_matches: 50          # matches kept per pair, spread uniformly over image 1 (the paper: 50)
ransac: {threshold_px: 2.0, iterations: 200}   # the 2-point RANSAC on the plane-induced homography
seed: 0                  # the RANSAC's random samples
