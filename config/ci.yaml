# Downsampled run for CI (use with --configfile config/ci.yaml): the sweeps of config/sweeps
# with fewer seeds, steps and densities. Each entry of `sweep_overrides` is merged onto the
# sweep file of that name (config/README.md), so a change to a sweep file reaches CI too.
# Takes well under 3 minutes on 2 cores.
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
