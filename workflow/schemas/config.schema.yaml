$schema: "https://json-schema.org/draft/2020-12/schema"
title: lga workflow configuration
description: >
  Top-level configuration of the lga workflow (config/config.yaml, overridden by --configfile
  or --config). Each sweep is a separate YAML file in `sweeps_dir`, see sweep.schema.yaml.
type: object
additionalProperties: false

properties:
  sweeps_dir:
    type: string
    default: config/sweeps
    description: >
      Folder of sweep files (*.yaml), relative to the working directory. Every file is one
      sweep; adding a sweep means dropping a file here.
  sweep_overrides:
    type: object
    default: {}
    description: >
      Changes to sweeps of `sweeps_dir`, by sweep name: each value holds keys of a sweep file
      (sweep.schema.yaml) merged onto that sweep before it is checked. Mappings (`set`, `axes`,
      `resources`) merge key by key, any other value (a number, an axis's list) replaces the
      file's, `null` removes a key. An override of a sweep that does not exist is an error.
      config/ci.yaml uses this to run the same sweeps downsampled.
    propertyNames:
      pattern: "^[A-Za-z][A-Za-z0-9_]*$"
    additionalProperties:
      type: object
      description: Any key of a sweep file except `name` (the override is found by it).
  master_seed:
    type: integer
    minimum: 0
    default: 0
    description: Master seed passed to every `lga run`; with the replicate number it fixes a run.
  threads:
    type: integer
    minimum: 1
    default: 1
    description: >
      Threads per simulation job (`lga run --threads`). One single-threaded job per core is
      fastest on the paper's small grids.
  kernel:
    enum: [null, specialised, shared, auto]
    default: null
    description: >
      The compiled kernel of the simulation jobs (LGA_KERNEL, docs/performance.md):
      `specialised` compiles one for each rule set, with the rules that are off left out
      (faster steps, one compile of 8-15 s per rule set on a 2-core machine); `shared`
      compiles one for every rule set (12-20 s once); `auto`, which config/config.yaml sets,
      takes the specialised kernel for a run of at least 1e10 site updates (replicas x steps x
      cells: the discharge silos) and the shared one for the rest. The workflow's many short
      jobs use about 15 rule sets, so a compile for each does not pay: end to end it ran
      faster on the shared kernel than on the specialised one. null keeps $LGA_KERNEL, by
      default `specialised`. The results are the same either way.
  bootstrap_resamples:
    type: integer
    minimum: 10
    default: 2000
    description: Bootstrap resamples for the confidence intervals of rho_c and the peak flow.
  confidence:
    type: number
    exclusiveMinimum: 0
    exclusiveMaximum: 1
    default: 0.95
    description: Confidence level of every interval in the aggregate tables and figures.
  sim_resources:
    type: object
    default: {}
    additionalProperties: false
    description: >
      Default resources of one simulation job (a sweep's `resources` overrides them). Used by
      cluster executors; local runs ignore them.
    properties:
      mem_mb:
        type: integer
        minimum: 1
        default: 2000
        description: Memory per simulation job in MB.
      runtime:
        type: integer
        minimum: 1
        default: 60
        description: Wall time per simulation job in minutes.
  figures:
    type: object
    default: {}
    additionalProperties: false
    description: >
      Source of each paper figure: a sweep name, or `sweep/point` to pick one point for the
      single-point figures. Snapshot and trace figures use the first point of the sweep (in
      sorted point order) unless a point is given; fig12 draws every point of its sweep; fig13
      draws every group of non-density axes. `null` skips the figure.
    properties:
      fig06:
        type: [string, "null"]
        default: box_entropy
        description: Box snapshots (needs `snapshots`).
      fig07:
        type: [string, "null"]
        default: box_entropy
        description: Box ensemble entropy vs step (needs `entropy`).
      fig08:
        type: [string, "null"]
        default: hopper
        description: Hopper snapshots (needs `snapshots`).
      fig09:
        type: [string, "null"]
        default: hopper
        description: Hopper outflow per step and 10-step running mean (needs `trace`).
      fig10:
        type: [string, "null"]
        default: pipe
        description: Pipe snapshots (needs `snapshots`).
      fig11:
        type: [string, "null"]
        default: pipe
        description: Pipe space-time density diagram (needs `spacetime`).
      fig12:
        type: [string, "null"]
        default: jam_snapshots
        description: Jam snapshots, one row per point (needs `snapshots`).
      fig13:
        type: [string, "null"]
        default: jam_density
        description: Flow rate and jam probability vs density (needs `summary` and a density axis).
      fig14:
        type: [string, "null"]
        default: clog_width
        description: >
          Jam probability vs outlet width and the (density, width) map (needs `summary` and
          axes `outlet_width` and `density`).
      fig15:
        type: [string, "null"]
        default: clog_width
        description: >
          Time to the first clog per outlet width (needs `trace` with `record_every: 1` and
          an axis `outlet_width`).
      fig19:
        type: [string, "null"]
        default: clog_avalanches
        description: >
          Avalanche sizes between clogs per outlet width (needs `avalanches`, i.e. the jam
          scene with `recirculate: true`, and an axis `outlet_width`).
  animations:
    type: object
    default: {}
    description: >
      GIF animations, results/animations/NAME.gif, from the snapshots of a sweep (`sweep` or
      `sweep/point`; default its first point). `null` skips one. Extra names may be added.
    additionalProperties:
      type: [string, "null"]
    propertyNames:
      pattern: "^[A-Za-z][A-Za-z0-9_]*$"
    properties:
      box:
        type: [string, "null"]
        default: box_entropy
        description: Box animation.
      hopper:
        type: [string, "null"]
        default: hopper
        description: Hopper animation.
      pipe:
        type: [string, "null"]
        default: pipe
        description: Pipe animation.
      jam:
        type: [string, "null"]
        default: jam_snapshots/density=0.3
        description: Jam animation (the jamming density).
