# python -m posenet_lab.calibrate run=RUN_DIR [ckpt=best] [data.root=DIR]
#
# Recalibrate the predicted sigma of a run whose model has an uncertainty head (model.uncertainty=gaussian|laplace)
# on held-out pairs: writes RUN_DIR/checkpoints/calibrated.ckpt and RUN_DIR/calibration/ (posenet_lab/calibrate.py).
# Then: python -m posenet_lab.evaluate run=RUN_DIR ckpt=calibrated data.root=<pairs it was not fitted on>.
run: ???                 # a training run (RUN_DIR)
ckpt: best               # the checkpoint to calibrate: best | last | a checkpoint path
data:
  root: null             # the fitting pairs; default: the run's validation split (<the run's data.root>/val)
  format: native         # native | posenet_planar
  target: null           # ground truth at the exposure start | mid; default: the run's data.target
  limit: null            # the first N pairs only
  skip_incomplete: false
batch_size: 32
export: true             # also export the calibrated network into RUN_DIR/calibration/export/
overwrite: false         # replace an earlier calibrated.ckpt and calibration/

hydra:
  run:
    dir: outputs/hydra/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
