description: >
  Fig. 18. Peng and Herrmann's conditions for waves: dissipation p 0 vs 0.1 and rough walls
  (wall_roughness 0 vs 0.5) in the 200 x 10 pipe at densities 0.5 and 0.85, 5 runs x 10,000
  steps per point, measured as kinematic_density.
scene: pipe
steps: 10000
seeds: 5
set:
  H: 200
  W: 10
  g: 0.2
  friction: false
axes:
  density: [0.5, 0.85]
  p: [0.0, 0.1]
  wall_roughness: [0.0, 0.5]
outputs: [summary]
