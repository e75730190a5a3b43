# python -m posenet_lab.vio.closed_loop run=RUN_DIR flight=hover|figure8|shuttle [duration_s=20] [state=vio|truth]
#
# A simulated quadrotor (the flight simulator's vehicle, sensors, floor and renderer: conf/fly.yaml, every setting of
# which applies here) follows the flight preset with a PID controller that sees only the VIO's estimate; frames are
# rendered as it flies and the network refines the filter's prior on each. Writes RUN_DIR/vio/closed_loop/<flight>/.
defaults:
  - fly
  - methods: default     # run, ckpt, backend, equalize, max_matches, ransac, seed
  - vio: default
  - _self_

backend: torchscript     # the network's exported form, as a flight computer runs it
measurement: network     # a method (network, sift, orb, ..., zero) | none (IMU and range finder alone)
state: vio               # what the controller sees: vio (the estimate) | truth (the true state)
compare_truth: true      # also fly with the true state in the loop (the reference for the tracking error)
duration_s: 20.0
out: null                # default RUN_DIR/vio/closed_loop/<flight>
floor:
  margin_m: 3.0          # floor beyond the reference's footprint: room for tracking errors

controller:
  kp: 4.0                # 1/s^2
  kd: 3.0                # 1/s
  ki: 0.5                # 1/s^3
  max_tilt_deg: 40.0
  attitude_time_constant_s: 0.04   # the attitude follows its command with this first-order lag

limits:
  max_tracking_error_m: 2.0   # beyond it the run stops as diverged (with what it flew written)
