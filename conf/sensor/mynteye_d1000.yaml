# Modelled on the paper's flight camera (a MYNT EYE D1000-120, section IV-C): 30 fps grey frames exposed for a fixed
# 20 ms in an indoor arena, darker than the renders' light. The exposure and frame rate are the paper's; the sensor's
# figures (full well, read noise, gain, response, vignetting of a 120-degree lens) are those of a typical small
# global-shutter CMOS sensor, assumed, not the camera's datasheet. Use with a flight's camera_timing.exposure_s=0.02.
name: mynteye_d1000
light: 0.45               # the arena's light against the renders': a 20 ms frame is 90 % as bright as its render
exposure: fixed           # the paper's flights fixed the exposure (20 ms; 10 ms in the closed loop)
reference_exposure_s: 0.01
gain: 1.0
full_well_e: 6000.0       # electrons at full scale, gain 1
read_noise_e: 6.0
gamma: 1.0
vignetting: 0.3           # irradiance lost at the corners of the undistorted, cropped view
