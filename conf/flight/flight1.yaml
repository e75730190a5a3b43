# The paper's flight 1 (table "Network and SURF Evaluated by Flight Dataset"): mean / max distance-scaled speed |v|/h of 0.3 / 1.3 1/s over one minute.
# Dashes along x (shuttle-like bursts), a slow lateral wander and height changes; constant heading.
name: flight1
origin: [0.0, 0.0]
height_m: 1.5
yaw: constant
yaw_deg: 0.0
yaw_rate_deg_s: 0.0
terms:
  - {axis: x, kind: dash, amplitude_m: 1.99, period_s: 20.0, phase_deg: 0.0, sharpness: 2.73}
  - {axis: y, kind: sine, amplitude_m: 0.6, period_s: 30.0, phase_deg: 30.0}
  - {axis: z, kind: sine, amplitude_m: 0.2, period_s: 15.0, phase_deg: 60.0}
