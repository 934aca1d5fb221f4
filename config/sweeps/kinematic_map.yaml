description: >
  Fig. 18. Pipe spectrum exponent and wave presence against density and landing (the
  rest-particle exclusion probability): 200 x 10, g 0.2, p 0.1, 5 runs x 10,000 steps per
  point, measured as kinematic_density.
scene: pipe
steps: 10000
seeds: 5
set:
  H: 200
  W: 10
  g: 0.2
  p: 0.1
  friction: false
axes:
  density: [0.3, 0.5, 0.7, 0.85, 0.95]
  landing: [0.1, 0.3, 0.5]
outputs: [summary]
