# High-speed shuttle between two waypoints 7 m apart (dwell, dash at up to 5.7 m/s, dwell), constant heading,
# 8 s a round trip.
name: shuttle
origin: [0.0, 0.0]
height_m: 1.5
yaw: constant
yaw_deg: 0.0
yaw_rate_deg_s: 0.0
terms:
  - {axis: x, kind: dash, amplitude_m: 3.5, period_s: 8.0, phase_deg: 0.0, sharpness: 2.0}
