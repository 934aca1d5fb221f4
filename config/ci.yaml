# Downsampled run for CI (use with --configfile config/ci.yaml): the sweeps of config/sweeps
# with fewer seeds, steps and densities. Each entry of `sweep_overrides` is merged onto the
# sweep file of that name (config/README.md), so a change to a sweep file reaches CI too.
# The study settings (`studies`) are those of config/config.yaml.
bootstrap_resamples: 200
sweep_overrides:
  # 10 runs x 600 steps: plateau within ~0.3 % of its expectation (docs/performance.md)
  box_entropy: {seeds: 10, steps: 600, snapshot_every: 100}
  hopper: {seeds: 2, steps: 1000}
  # Fig. 13 with 12 densities (0.02 steps across the transition), 8 runs x 1500 steps per
  # density: from the run-time/error benchmark (docs/performance.md) an error of rho_c of about
  # 0.005 against the paper-scale reference and a CI about 0.02 wide.
  jam_density:
    seeds: 8
    steps: 1500
    axes:
      density: [0.05, 0.10, 0.15, 0.18, 0.20, 0.22, 0.24, 0.26, 0.30, 0.40, 0.60, 1.00]
  jam_snapshots: {seeds: 1, steps: 1000}
  pipe: {seeds: 1, steps: 2000, snapshot_every: 250}
  # Fig. 19, avalanches: 4 widths, 1 run x 20,000 steps (tens of avalanches each)
  clog_avalanches: {seeds: 1, steps: 20000, axes: {outlet_width: [2, 3, 4, 5]}}
  # Fig. 21: the flat-bottomed silo's twin of clog_avalanches, same downsampling
  clog_avalanches_flat: {seeds: 1, steps: 20000, axes: {outlet_width: [2, 3, 4, 5]}}
  # Fig. 24: the interplay silo at 1 fill, 1 landing and g, 1 p, 2 runs x 5000 steps each
  # (tens of clogs at fill 0.8 and at landing 0.1; the flowing stretches are long enough for
  # the wave bands)
  interplay: {seeds: 2, steps: 5000, axes: {density: [0.8]}}
  interplay_params: {seeds: 2, steps: 5000, axes: {landing: [0.1], g: [0.2]}}
  interplay_p: {seeds: 2, steps: 5000, axes: {p: [0.05]}}
  # its rho_c scans at one landing, g and p, 2 fills either side of the onset, 2 runs x 2000
  # (one simulation job each)
  interplay_rhoc:
    seeds: 2
    steps: 2000
    points_per_job: 2
    axes: {landing: [0.1], g: [0.2], density: [0.3, 0.5]}
  interplay_rhoc_p: {seeds: 2, steps: 2000, points_per_job: 2, axes: {p: [0.05], density: [0.3, 0.7]}}
  # Figs. 14-15: 4 widths x 3 densities (each density's D_c inside the widths), 8 runs of
  # 1000 steps (every run clogs or empties within about 500 steps).
  clog_width:
    seeds: 8
    steps: 1000
    axes: {outlet_width: [3, 6, 9, 12], density: [0.10, 0.20, 0.30]}
  # Figs. 16-18, downsampled: a 200 x 60 silo, 3 widths x 3 runs x 1500 steps; 2 container
  # widths at one outlet; 3 fill heights; the pipe at 3 densities and a 2 x 2 map, 2 runs x
  # 2000 steps each (the wave protocol needs >= 740 steps).
  discharge_width:
    seeds: 3
    steps: 1500
    set: {H: 200, W: 60, density: 0.9}
    axes: {outlet_width: [3, 5, 8]}
  discharge_walls:
    seeds: 2
    steps: 1500
    set: {H: 200, density: 0.9}
    axes: {W: [40, 80], outlet_width: [5]}
  discharge_height:
    seeds: 2
    steps: 1500
    set: {H: 200, W: 60}
    axes: {density: [0.2, 0.5, 0.9]}
  kinematic_density: {seeds: 2, steps: 2000, axes: {density: [0.2, 0.5, 0.7, 0.85, 1.0]}}
  kinematic_map: {seeds: 2, steps: 2000, axes: {density: [0.5, 0.85], landing: [0.1, 0.3]}}
  kinematic_checks: {seeds: 2, steps: 2000, axes: {density: [0.85]}}
  # Fig. 20: c against g at one p, 2 runs x 2000 steps (the plug analysis needs >= 900)
  kinematic_gp: {seeds: 2, steps: 2000, axes: {g: [0.1, 0.4], p: [0.1]}}
  # adaptive twin of Fig. 13, downsampled (docs/adaptive.md): 1500 steps as jam_density above,
  # a 0.1-step backbone of 3 runs, rounds of 20 runs until rho_c is +-0.015
  jam_adapt:
    steps: 1500
    adapt: {halfwidth: 0.015, backbone: {step: 0.1, seeds: 3}, batch: 20, max_runs: 400}
  # Figs. 22-23 downsampled: 2 (g, p) slices and 2 outlet widths, to +-0.03
  jam_phase:
    steps: 1500
    axes: {g: [0.2, 0.3], p: [0.1]}
    adapt: {halfwidth: 0.03, backbone: {step: 0.1, seeds: 2}, batch: 10, max_runs: 120}
  jam_outlet_adapt:
    steps: 1500
    axes: {outlet_width: [4, 8]}
    adapt: {halfwidth: 0.03, backbone: {step: 0.1, seeds: 2}, batch: 10, max_runs: 120}
