# Hovering 1 m above the floor with a slow few-centimetre drift (position hold), constant heading.
name: hover
origin: [0.0, 0.0]        # north, east (m)
height_m: 1.0             # mean height of the body above the floor
yaw: constant             # constant (yaw_deg + yaw_rate_deg_s * t) | velocity (along the horizontal velocity + yaw_deg)
yaw_deg: 0.0
yaw_rate_deg_s: 0.0
# p(t) = [origin, -height_m] + sum of terms; kind sine: A sin(2 pi t / T + phase);
# kind dash: A tanh(k sin(2 pi t / T + phase)) / tanh(k) (k = sharpness: dwell at +-A, fast crossings)
terms:
  - {axis: x, kind: sine, amplitude_m: 0.04, period_s: 11.0, phase_deg: 0.0}
  - {axis: y, kind: sine, amplitude_m: 0.03, period_s: 7.0, phase_deg: 40.0}
  - {axis: z, kind: sine, amplitude_m: 0.02, period_s: 5.0, phase_deg: 80.0}
