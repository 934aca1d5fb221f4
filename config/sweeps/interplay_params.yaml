description: >
  Fig. 24. The interplay silo (interplay.yaml) at a fill of 0.7 with the
  rates that make the waves varied: landing (the probability that a mover stops on a resting
  grain) and g; time to clog, clog hazard and wave speed per point. Simulated and measured
  only in workflow/rules/interplay.smk (interplay_point), like interplay.yaml.
scene: jam
steps: 30000
seeds: 6
set:
  H: 400
  W: 16
  p: 0.1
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
  landing: [0.1, 0.3, 0.5]
  g: [0.1, 0.2, 0.4]
