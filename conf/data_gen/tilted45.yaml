# Pairs for a camera mounted 45 deg forward of the body's down axis (UZH-FPV's indoor-45 mount, data_gen.simulate's
# camera=tilted45): the paper's envelope with camera 1's roll (the turn about the image's x axis that the mount
# adds) centred near 45 deg instead of 0.
#
# With the drone level the mount looks 45 deg off the nadir; the drone's pitch adds to the camera's roll and the
# drone's roll becomes the camera's pitch. The network camera (90 x 70 deg, docs/conventions.md) sees the horizon once
# it looks much more than 45 deg off the nadir (at roll 45 its top corners are 82 deg off), so the envelope is
# roll 30..52 deg, pitch +-15 deg, and pairs whose rays pass placement.max_ray_angle_deg = 85 (either image,
# motion included) are redrawn (58 % of the draws; docs/measurements.md). A faster forward flight tilts such a
# camera further; its frames then see walls or the horizon at the top, which no floor-only pair contains (train
# those with a narrower network camera).
defaults:
  - paper
  - _self_

name: tilted45
attitude_deg: {roll: [30, 52], pitch: [-15, 15], yaw: [-180, 180]}
