# The paper's flight 4 (table "Network and SURF Evaluated by Flight Dataset"): mean / max distance-scaled speed |v|/h of 1.4 / 3.9 1/s over one minute.
# Dashes along x (shuttle-like bursts), a slow lateral wander and height changes; constant heading.
name: flight4
origin: [0.0, 0.0]
height_m: 1.2
yaw: constant
yaw_deg: 0.0
yaw_rate_deg_s: 0.0
terms:
  - {axis: x, kind: dash, amplitude_m: 2.38, period_s: 6.0, phase_deg: 0.0, sharpness: 1.37}
  - {axis: y, kind: sine, amplitude_m: 0.8, period_s: 12.0, phase_deg: 30.0}
  - {axis: z, kind: sine, amplitude_m: 0.2, period_s: 10.0, phase_deg: 60.0}
