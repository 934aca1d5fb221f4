description: >
  Issue 24, part 2d. The onset of clogging in the interplay silo (interplay.yaml) against the
  rates that make the waves: fill densities 0.2-1.0 at landing 0.1, 0.3, 0.5 and g 0.2, 0.4;
  a run counts as jammed when it clogs at least once in its 10,000 steps from the fresh fill;
  rho_c per landing and g from the logistic fit (workflow/rules/interplay.smk, interplay_rhoc).
scene: jam
steps: 10000
seeds: 6
set:
  H: 400
  W: 16
  p: 0.1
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
  g: [0.2, 0.4]
  density: [0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
outputs: [summary, avalanches]
