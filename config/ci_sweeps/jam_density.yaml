description: >
  CI (downsampled): Fig. 13 with 12 densities (0.02 steps across the transition), 8 runs x
  1500 steps per density. From the run-time/error benchmark (docs/performance.md) this implies
  an error of rho_c of about 0.005 against the paper-scale reference and a CI about 0.02 wide.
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
  density: [0.05, 0.10, 0.15, 0.18, 0.20, 0.22, 0.24, 0.26, 0.30, 0.40, 0.60, 1.00]
outputs: [summary, trace]
record_every: 10
