# lga workflow configuration (schema with every field's meaning and default:
# workflow/schemas/config.schema.yaml). Each sweep is one file in `sweeps_dir`.
sweeps_dir: config/sweeps
master_seed: 0
threads: 1
bootstrap_resamples: 2000
# the jobs' compiled kernel (LGA_KERNEL): `auto`, one shared kernel for every rule set, and a
# kernel of their own for the runs of at least 1e10 site updates (the discharge silos, whose
# steps are faster on it). A kernel per rule set everywhere has faster steps in the light
# scenes too, but the workflow uses about 15 rule sets in many short jobs, whose compiles cost
# more than the faster steps save (docs/performance.md). null keeps $LGA_KERNEL.
kernel: auto
confidence: 0.95
sim_resources:
  mem_mb: 2000
  runtime: 60

# How the studies beyond the paper (Figs. 16-24) measure their runs, and the reference numbers
# they take from other studies; the schema gives each setting's meaning and range.
studies:
  discharge:
    beverloo_max_width: 10
  kinematic:
    flux_every: 10
    coherence_min: 0.3
    run_step_seconds: 2.5e-5
  interplay:
    pipe_wave_speed: -0.133
    measure:
      outlet_rows: 16
      before: 100
      gap: 10
      controls: 400
      rng_seed: 0
      state_window: 20
      shock_quantile: 0.75
      settle: 600
      front_threshold: 2.0
      bands: [[0, 40], [40, 100], [100, 200], [200, 320]]
      permutations: 9999

# Source sweep (or sweep/point) of each paper figure; null skips a figure.
figures:
  fig06: box_entropy
  fig07: box_entropy
  fig08: hopper
  fig09: hopper
  fig10: pipe
  fig11: pipe
  fig12: jam_snapshots
  fig13: jam_density
  fig14: clog_width
  fig15: clog_width
  fig19: clog_avalanches

# GIF animations, results/animations/NAME.gif, from a sweep's snapshots.
animations:
  box: box_entropy
  hopper: hopper
  pipe: pipe
  jam: jam_snapshots/density=0.3
