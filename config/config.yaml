# lga workflow configuration (schema with every field's meaning and default:
# workflow/schemas/config.schema.yaml). Each sweep is one file in `sweeps_dir`.
sweeps_dir: config/sweeps
master_seed: 0
threads: 1
bootstrap_resamples: 2000
# the jobs' compiled kernel (LGA_KERNEL): `auto`, one shared kernel for every rule set, and a
# kernel of their own for the runs of at least 1e10 site updates (the discharge silos, whose
# steps are 1.13-1.2x faster on it). A kernel per rule set everywhere has faster steps in the
# light scenes, but the workflow uses about 15 rule sets in many short jobs: measured, every
# figure took 804 s cold and 734 s warm that way against 692 and 658 s on the shared kernel
# (docs/performance.md). null keeps $LGA_KERNEL.
kernel: auto
confidence: 0.95
sim_resources:
  mem_mb: 2000
  runtime: 60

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
