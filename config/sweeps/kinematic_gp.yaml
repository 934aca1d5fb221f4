description: >
  Fig. 20. The pipe's wave speed against gravity g and dissipation p (kinematic-wave theory of a
  triangular fundamental diagram says the jam speed changes with them, not with the mean
  density): 200 x 10, density 0.85, landing 0.3, g 0.1-0.4 x p 0.05-0.2, 5 runs x 10,000
  steps per point, measured as kinematic_density (flux, waves, plugs and gaps).
scene: pipe
steps: 10000
seeds: 5
set:
  H: 200
  W: 10
  density: 0.85
  friction: false
axes:
  g: [0.1, 0.2, 0.4]
  p: [0.05, 0.1, 0.2]
outputs: [summary]
