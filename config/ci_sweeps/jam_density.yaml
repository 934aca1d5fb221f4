description: >
  CI (downsampled): Fig. 13 with 10 densities, 8 runs x 1500 steps per density.
scene: jam
steps: 1500
seeds: 8
set:
  H: 200
  W: 20
  g: 0.2
  p: 0.1
  mu: 0.02
  wall_roughness: 0.5
  friction: true
  friction_region: narrow
  outlet_width: 6
  neck_length: 4
  funnel_slope: 1
axes:
  density: [0.05, 0.10, 0.15, 0.20, 0.25, 0.30, 0.40, 0.60, 0.80, 1.00]
outputs: [summary, trace]
record_every: 10
