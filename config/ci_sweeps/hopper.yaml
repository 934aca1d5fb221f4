description: >
  CI (downsampled).
  Figs. 8 and 9. Hopper discharge: 200 x 50 container filled to 70 %, gravity and dissipation,
  a funnel above a bottom outlet; density waves and a constant discharge rate.
scene: hopper
steps: 1000
seeds: 2
set:
  H: 200
  W: 50
  g: 0.2
  p: 0.1
  density: 0.7
  friction: false
outputs: [trace, summary, snapshots]
snapshot_every: 50
