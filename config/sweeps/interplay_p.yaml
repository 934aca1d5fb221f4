description: >
  Fig. 24. The interplay silo (interplay.yaml) at a fill of 0.7, landing
  0.3 and g 0.2 with the dissipation p varied (the probability that a collision stops a
  particle): time to clog, clog hazard, wave speed and amplitude per point. p = 0.1 is the
  point landing 0.3, g 0.2 of interplay_params (the same runs). Simulated and measured only in
  workflow/rules/interplay.smk (interplay_point), like interplay.yaml.
scene: jam
steps: 30000
seeds: 6
set:
  H: 400
  W: 16
  g: 0.2
  landing: 0.3
  density: 0.7
  mu: 0.008
  load_ref: 0
  wall_roughness: 0.5
  friction: true
  friction_region: narrow
  outlet_width: 8
  neck_length: 4
  funnel_slope: 0
  recirculate: true
  clog_steps: 200
axes:
  p: [0.05, 0.1, 0.2, 0.3]
