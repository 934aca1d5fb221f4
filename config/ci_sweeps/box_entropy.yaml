description: >
  CI (downsampled: 10 runs x 600 steps; plateau within ~0.3 % of its expectation, docs/performance.md).
  Figs. 6 and 7. Free expansion in a closed box: 10 % of the box's particles start in a 20 x 20
  corner, no gravity, no dissipation; snapshots and the ensemble entropy over 50 runs.
scene: box
steps: 600
seeds: 10
set:
  H: 100
  W: 100
  g: 0.0
  p: 0.0
  density: 0.1
  friction: false
  fill_h: 20
  fill_w: 20
outputs: [entropy, snapshots]
snapshot_every: 100
