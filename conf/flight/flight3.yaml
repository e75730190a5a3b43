# The paper's flight 3 (table "Network and SURF Evaluated by Flight Dataset"): mean / max distance-scaled speed |v|/h of 1.2 / 3.2 1/s over one minute.
# Dashes along x (shuttle-like bursts), a slow lateral wander and height changes; constant heading.
name: flight3
origin: [0.0, 0.0]
height_m: 1.5
yaw: constant
yaw_deg: 0.0
yaw_rate_deg_s: 0.0
terms:
  - {axis: x, kind: dash, amplitude_m: 3.18, period_s: 7.5, phase_deg: 0.0, sharpness: 1.22}
  - {axis: y, kind: sine, amplitude_m: 1.0, period_s: 15.0, phase_deg: 30.0}
  - {axis: z, kind: sine, amplitude_m: 0.3, period_s: 10.0, phase_deg: 60.0}
