# An eight-shape flight (6 m x 3 m) with the heading along the velocity and the height changing, 12 s a loop.
name: figure8
origin: [0.0, 0.0]
height_m: 1.5
yaw: velocity
yaw_deg: 0.0
yaw_rate_deg_s: 0.0
terms:
  - {axis: x, kind: sine, amplitude_m: 3.0, period_s: 12.0, phase_deg: 0.0}
  - {axis: y, kind: sine, amplitude_m: 1.5, period_s: 6.0, phase_deg: 0.0}
  - {axis: z, kind: sine, amplitude_m: 0.4, period_s: 12.0, phase_deg: 90.0}
