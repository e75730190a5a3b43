# Paper section IV-A: sharp pairs (0.2 ms exposure) with the training velocities: growing visual disparity.
defaults:
  - paper
  - _self_

name: disparity_sweep
split_sizes: {train: 5000, val: 5000, test: 5000}
timing:
  exposure_s: [0.0002, 0.0002]
body_rates_deg: {x: [0, 0], y: [0, 0], z: [0, 0]}
