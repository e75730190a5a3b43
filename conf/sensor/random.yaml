# A sensor drawn per pair (or per flight) for training robust networks: each [low, high] range is drawn uniformly
# from the sample's own random stream (data_gen/sensor.py). The light spans a bright floor to a dim arena; the camera
# exposes automatically, up to 20 ms, then raises the gain, up to 8x.
name: random
light: [0.1, 1.0]
exposure: auto
reference_exposure_s: 0.01
max_exposure_s: 0.02
max_gain: 8.0
full_well_e: [3000.0, 20000.0]
read_noise_e: [1.0, 10.0]
gamma: [1.0, 1.5]
vignetting: [0.0, 0.4]
