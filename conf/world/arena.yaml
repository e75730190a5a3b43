# @package _global_
# An indoor drone arena as the paper describes its flights' (section IV-C: "big motion blur and scenes lacking
# texture"): texture-poor floors (foam mats, concrete, tiles) with sparse tape markings, under the arena's dimmer light,
# seen by a sensor modelled on the paper's MYNT EYE D1000-120 with its 20 ms exposure. For pairs and flights alike:
#   python -m data_gen.simulate flight=flight4 world=arena out=DIR
#   python -m data_gen.generate world=arena split=test num_pairs=1000 out=DIR
# Calibrated so that SIFT fails (fewer than 2 RANSAC inliers) about as often as SURF did on the paper's real flights
# (8.6 % on its fastest), on tuning flights that no reported table uses (seed=2; docs/flights.md#worlds).
defaults:
  - override /textures: indoor
  - override /sensor: mynteye_d1000

textures:
  contrast: 0.5
  markings_per_mpx: 40.0
sensor:
  light: 0.45
