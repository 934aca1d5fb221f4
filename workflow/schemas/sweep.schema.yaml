$schema: "https://json-schema.org/draft/2020-12/schema"
title: lga sweep
description: >
  One sweep of lga simulations: a scene, fixed parameters (`set`) and axes whose cartesian
  product is the set of sweep points. Each point runs all its seeds; one simulation job runs
  one or several points (`points_per_job`).
  One YAML file in the sweeps folder (config `sweeps_dir`) is one sweep.
# This file is the part of the schema that is not about scenes. The scene part (the `scene`
# names, the `outputs` names, and for each scene which parameters `set` and `axes` take, with
# their types, ranges and choices) is generated from the package's parameter tables
# (lga/model/scenes.py) by lga.sweeps.spec.sweep_schema when the workflow starts, so the workflow accepts
# exactly the parameter values `lga run --set` does. The complete schema:
#   python -m lga.sweeps.spec workflow/schemas/sweep.schema.yaml
type: object
additionalProperties: false
required: [scene]

properties:
  name:
    type: string
    pattern: "^[A-Za-z][A-Za-z0-9_]*$"
    description: >
      Sweep name, used in result paths (results/sweeps/NAME/...). Letters, digits and
      underscores, starting with a letter. Default: the file name without `.yaml`.
  description:
    type: string
    default: ""
    description: Free text describing what the sweep is for.
  scene:
    type: string
    description: >
      Scene to simulate (`lga scenes` lists them). Required, no default. The allowed names are
      added from the package (lga.model.scenes.SCENES) when the schema is built, see the top.
  steps:
    type: integer
    minimum: 1
    default: 1000
    description: Steps per run (`lga run --steps`).
  seeds:
    type: integer
    minimum: 1
    default: 1
    description: >
      Number of replicates per point; replicate numbers 0 .. seeds-1. At most 1,000,000 (the
      maximum of this and of the other integer run options is added from the package, as
      `lga run` allows them: lga.sweeps.spec.option_maxima).
  set:
    type: object
    default: {}
    description: >
      Scene parameters held fixed over the sweep (parameter -> value). Which parameters the
      scene has, their types, ranges and choices come from the package (see the top).
  axes:
    type: object
    default: {}
    description: >
      Swept scene parameters (parameter -> non-empty list of distinct values). The sweep points
      are the cartesian product of all lists, at most 200,000 points (lga.sweeps.spec.MAX_POINTS).
      A parameter may not be both in `set` and in `axes`. Parameters, types and ranges as for
      `set`; values are distinct as canonical text (0.1 and 0.10 are one value), checked by
      lga.sweeps.spec after the types.
  outputs:
    type: array
    minItems: 1
    uniqueItems: true
    default: [summary]
    description: >
      Files each point writes: trace (per-step Parquet), summary (one row per seed), snapshots
      (packed npz), entropy (ensemble entropy per step), spacetime (per-row density per step).
      Aggregates (summary/stats/critical tables) need `summary`. The allowed names are added
      from the package (lga.sweeps.points.OUTPUT_FILES).
  snapshot_every:
    type: integer
    minimum: 1
    default: 100
    description: Interval in steps between snapshots (used when `snapshots` is an output).
  record_every:
    type: integer
    minimum: 1
    default: 1
    description: Interval in steps between trace rows (`lga run --record-every`).
  quiet_steps:
    type: integer
    minimum: 0
    default: 500
    description: >
      A run is jammed when particles remain and none left in its last quiet_steps steps
      (`lga run --quiet-steps`; 0: jammed whenever particles remain at the end).
  precision_bits:
    type: integer
    minimum: 1
    maximum: 32
    default: 16
    description: >
      Random bits per probability: each probability is realised as t / 2**bits
      (`lga run --precision-bits`).
  points_per_job:
    oneOf:
      - type: integer
        minimum: 1
      - const: auto
    default: auto
    description: >
      Sweep points run by one simulation job (one process). `auto`: enough points for about 10 s
      of simulation per job (estimated from steps x seeds x cells), with at least 4 jobs when
      the sweep has 4 points or more; 1: one job per point. Each point still writes its own
      files (results/sweeps/NAME/POINT/...); a job that is stopped reruns whole. A sweep has at
      most 2,048 jobs (lga.sweeps.jobs.MAX_JOBS): a number that makes more is refused, and
      `auto` puts more points in a job.
  manifests:
    oneOf:
      - type: boolean
      - const: auto
    default: auto
    description: >
      Whether a simulation job declares one manifest per chunk
      (results/sweeps/NAME/chunks/chunkI.json: its points, their parameter keys and file
      checksums) instead of every file of its points, so that a sweep of many points builds
      its workflow in seconds. The points' files are the same either way. `auto`: for a sweep
      of more than 2,000 points whose per-point files no other rule reads (figures,
      animations, discharge, clogging, wave tables); `true` for any chunked sweep that no such
      rule reads; `false`: never. With manifests a chunk rerun skips the points whose files are
      complete and whose parameters did not change (docs/performance.md).
  resources:
    type: object
    default: {}
    additionalProperties: false
    description: >
      Per-job resources of this sweep's simulation jobs, overriding config `sim_resources`
      (useful on a cluster for long sweeps).
    properties:
      mem_mb:
        type: integer
        minimum: 1
        description: Memory per simulation job in MB. Default from config `sim_resources`.
      runtime:
        type: integer
        minimum: 1
        description: Wall time per simulation job in minutes. Default from config.
  adapt:
    type: object
    additionalProperties: false
    required: [axis, range, halfwidth, backbone, batch, max_runs]
    description: >
      Error-targeted sweep (docs/adaptive.md): instead of a grid along `axis`, rounds of runs
      placed where they shrink the 95 % CI of the critical value of P(jam) most, until its
      half-width is at most `halfwidth` (in `confirm` successive rounds) or a slice has
      `max_runs` runs. Every combination of `axes` is a slice, adapted on its own. `seeds` is
      not used (the rounds choose the runs); outputs must include `summary`.
    properties:
      axis:
        type: string
        description: Real-valued scene parameter whose critical value is estimated (density).
      range:
        type: array
        minItems: 2
        maxItems: 2
        items: {type: number}
        description: "[low, high] of the axis: the backbone's span and where runs may go."
      halfwidth:
        type: number
        exclusiveMinimum: 0
        description: Target half-width of the 95 % CI of the critical value.
      backbone:
        type: object
        additionalProperties: false
        required: [step, seeds]
        description: Coarse grid run first (round 0); it also gives the flow curve.
        properties:
          "step": {type: number, exclusiveMinimum: 0, description: Spacing of the grid.}
          seeds: {type: integer, minimum: 1, description: Runs per grid value.}
      batch:
        type: integer
        minimum: 1
        description: Runs of the pilot round (round 1), and the fewest of every later round.
      max_runs:
        type: integer
        minimum: 1
        description: Runs per slice at most (backbone included); then the slice stops.
      resolution:
        type: number
        exclusiveMinimum: 0
        default: 0.001
        description: Placed values are rounded to multiples of this (1, 2 or 5 x 10^k).
      confirm:
        type: integer
        minimum: 1
        default: 1
        description: Successive rounds whose CI must meet the target before a slice stops.
      compare:
        type: string
        default: ""
        description: >
          A fixed sweep of the same slice (name) whose critical density is drawn beside the
          adaptive result in the sweep's figure (results/figures/adapt_NAME.png).
