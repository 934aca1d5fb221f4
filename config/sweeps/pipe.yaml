description: >
  Figs. 10 and 11. Narrow pipe, periodic top to bottom, 85 % full: density waves that travel
  upward while the particles fall (rest-particle exclusion, landing 0.3 by default); space-time
  diagram over 10,000 steps.
scene: pipe
steps: 10000
seeds: 2
set:
  H: 200
  W: 10
  g: 0.2
  p: 0.1
  density: 0.85
  friction: false
outputs: [spacetime, snapshots]
snapshot_every: 500
