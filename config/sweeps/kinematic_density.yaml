description: >
  Fig. 17. Kinematic waves in the periodic pipe (Lee and Leibig's test): 200 x 10, g 0.2,
  p 0.1, landing 0.3 (the default), densities 0.1-1.0; per run the flux J and the wave speed c
  (lga.studies.pipe.pipe_wave_summary), measured in memory by the pipe jobs of
  workflow/rules/discharge.smk, which simulate each point once and write its run summaries
  too.
scene: pipe
steps: 10000
seeds: 10
set:
  H: 200
  W: 10
  g: 0.2
  p: 0.1
  friction: false
axes:
  density: [0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75,
            0.8, 0.85, 0.9, 0.95, 1.0]
outputs: [summary]
