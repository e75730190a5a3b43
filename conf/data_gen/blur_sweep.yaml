# Paper section IV-A: growing motion blur at a fixed speed.
defaults:
  - paper
  - _self_

name: blur_sweep
split_sizes: {train: 5000, val: 5000, test: 5000}
timing:
  exposure_s: [0.0002, 0.02]
velocity:
  mode: norm
  norm: 5.0
body_rates_deg: {x: [0, 0], y: [0, 0], z: [0, 0]}
