description: >
  Issue 24, part 2d. The onset of clogging in the interplay silo (interplay.yaml) against the
  rates that make the waves: fill densities 0.2-0.8 in steps of 0.025 (across every onset
  that the steps of 0.1 bracketed), 0.33-0.395 in steps of 0.005 (the onsets at landing 0.1
  and at g 0.4, landing 0.3, which the steps of 0.025 still left quasi-separated) and 0.9,
  1.0, at landing 0.1, 0.3, 0.5 and g 0.2, 0.4; a
  run counts as jammed when it clogs at least once in its 10,000 steps from the fresh fill;
  rho_c per landing and g from the logistic fit with its goodness of fit
  (workflow/rules/interplay.smk, interplay_rhoc). Only the clog records are written.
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
  density: [0.2, 0.225, 0.25, 0.275, 0.3, 0.325, 0.35, 0.375, 0.4, 0.425, 0.45, 0.475, 0.5,
            0.525, 0.55, 0.575, 0.6, 0.625, 0.65, 0.675, 0.7, 0.725, 0.75, 0.775, 0.8, 0.9, 1.0,
            0.33, 0.335, 0.34, 0.345, 0.355, 0.36, 0.365, 0.37, 0.38, 0.385, 0.39, 0.395]
outputs: [avalanches]
