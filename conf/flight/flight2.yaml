# The paper's flight 2 (table "Network and SURF Evaluated by Flight Dataset"): mean / max distance-scaled speed |v|/h of 0.6 / 2.5 1/s over one minute.
# Dashes along x (shuttle-like bursts), a slow lateral wander and height changes; constant heading.
name: flight2
origin: [0.0, 0.0]
height_m: 2.0
yaw: constant
yaw_deg: 0.0
yaw_rate_deg_s: 0.0
terms:
  - {axis: x, kind: dash, amplitude_m: 3.24, period_s: 12.0, phase_deg: 0.0, sharpness: 2.39}
  - {axis: y, kind: sine, amplitude_m: 1.0, period_s: 20.0, phase_deg: 30.0}
  - {axis: z, kind: sine, amplitude_m: 0.4, period_s: 15.0, phase_deg: 60.0}
