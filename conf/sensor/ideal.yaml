# The ideal camera (data_gen/sensor.py): each frame is its render rounded to 8 bits. The default of every data set and
# flight (every paper row): its bytes and identity are those of a data set made before the sensor model existed.
name: ideal
light: 1.0
exposure: fixed
gain: 1.0
full_well_e: .inf
read_noise_e: 0.0
gamma: 1.0
vignetting: 0.0
