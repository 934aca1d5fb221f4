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
    maximum: 9223372036854775807  # 2**63 - 1, as `lga run --master-seed`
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
      (faster steps, one compile per rule set); `shared` compiles one for every rule set
      (one compile in all); `auto`, which config/config.yaml sets,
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
  studies:
    type: object
    default: {}
    additionalProperties: false
    description: >
      How the studies beyond the paper (Figs. 16-24) measure their runs, and the reference
      numbers they take from other studies. Each value is part of the parameters of the jobs
      that use it, so a change reruns them.
    properties:
      discharge:
        type: object
        default: {}
        additionalProperties: false
        description: The discharge silos (Fig. 16, rules/discharge.smk).
        properties:
          beverloo_max_width:
            type: integer
            minimum: 1
            default: 10
            description: >
              Largest outlet width that the walls of the discharge_width silo do not limit
              (the wall check, docs/validation.md): the Beverloo fit of record (range
              `wall-free` of beverloo.parquet) uses the widths D <= this.
      kinematic:
        type: object
        default: {}
        additionalProperties: false
        description: >
          The pipe sweeps measured in memory (Figs. 17, 18 and 20, lga.studies.pipe,
          rules/discharge.smk).
        properties:
          flux_every:
            type: integer
            minimum: 1
            default: 10
            description: >
              Steps between the byte grids the flux of a run is measured on
              (lga.analysis.flux.vertical_flux).
          coherence_min:
            type: number
            minimum: 0
            maximum: 1
            default: 0.3
            description: >
              Ridge coherence at and above which waves count as present (with a wave speed
              whose interval excludes 0): the kinematic tables and Fig. 18.
          run_step_seconds:
            type: number
            exclusiveMinimum: 0
            default: 2.5e-5
            description: >
              Estimated seconds per step of one run (simulation with row counts and
              snapshots, flux, waves, plugs; docs/performance.md). It sizes the in-memory
              jobs, so that each carries a few points (about lga.sweeps.jobs.JOB_SECONDS of work)
              and pays its start-up once; it changes the jobs, not the results.
      interplay:
        type: object
        default: {}
        additionalProperties: false
        description: >
          Jamming and density waves in one container (Fig. 24, lga.studies.interplay,
          rules/interplay.smk).
        properties:
          pipe_wave_speed:
            type: number
            minimum: -1
            maximum: 1
            default: -0.133
            description: >
              The free pipe's wave speed at g 0.2, landing 0.3, in rows per step (negative:
              upstream), as measured by the pipe study (docs/validation.md, Fig. 20): the
              reference that Fig. 24 draws beside the compaction front. A measured number,
              not a setting; it changes when that measurement does.
          measure:
            type: object
            default: {}
            additionalProperties: false
            description: >
              How each run of the interplay sweeps is measured (lga.studies.interplay); the
              interplay files record these settings in their metadata (`measure`).
            properties:
              outlet_rows:
                type: integer
                minimum: 1
                default: 16
                description: The outlet region, this many full-width rows above the neck.
              before:
                type: integer
                minimum: 1
                default: 100
                description: Steps of each clog and control window of the outlet density.
              gap:
                type: integer
                minimum: 0
                default: 10
                description: >
                  Steps between the end of a window and the last exit of its clog (or its
                  random flowing time): the arch forming in the last few steps is left out.
              controls:
                type: integer
                minimum: 1
                default: 400
                description: Random flowing times per run, the controls of the clog windows.
              rng_seed:
                type: integer
                minimum: 0
                default: 0
                description: Seed of the random flowing times.
              state_window:
                type: integer
                minimum: 1
                default: 20
                description: >
                  Steps of the trailing mean of the outlet density that tells a dense outlet.
              shock_quantile:
                type: number
                minimum: 0
                maximum: 1
                default: 0.75
                description: >
                  A dense outlet is a trailing mean above this quantile of the run's flowing
                  steps.
              settle:
                type: integer
                minimum: 0
                default: 600
                description: >
                  Steps after each restart left out of the late (spontaneous) clog
                  measurements: by then the packing a broken clog leaves above the outlet has
                  drained, so what stays is what the flowing column brings.
              front_threshold:
                type: number
                exclusiveMinimum: 0
                default: 2.0
                description: >
                  The compaction front is the top of the packing denser than this (particles
                  per cell).
              bands:
                type: array
                minItems: 1
                default: [[0, 40], [40, 100], [100, 200], [200, 320]]
                description: >
                  Bands of rows whose waves are measured, each [lo, hi]: distances from the
                  outlet in rows. Their columns are named `{quantity}_{lo}_{hi}`.
                items:
                  type: array
                  minItems: 2
                  maxItems: 2
                  items:
                    type: integer
                    minimum: 0
              permutations:
                type: integer
                minimum: 1
                default: 9999
                description: >
                  Resamples of the permutation test of the clog windows against the random
                  ones; its smallest p-value is 1 / (permutations + 1).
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
