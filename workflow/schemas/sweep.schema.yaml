$schema: "https://json-schema.org/draft/2020-12/schema"
title: lga sweep
description: >
  One sweep of lga simulations: a scene, fixed parameters (`set`) and axes whose cartesian
  product is the set of sweep points. Each point is one simulation job that runs all seeds.
  One YAML file in the sweeps folder (config `sweeps_dir`) is one sweep.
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
    enum: [box, hopper, pipe, jam]
    description: Scene to simulate (`lga scenes` lists them). Required, no default.
  steps:
    type: integer
    minimum: 1
    default: 1000
    description: Steps per run.
  seeds:
    type: integer
    minimum: 1
    default: 1
    description: Number of replicates per point; replicate numbers 0 .. seeds-1.
  set:
    type: object
    default: {}
    additionalProperties: false
    description: Scene parameters held fixed over the sweep (parameter -> value).
    properties:
      H: {$ref: "#/$defs/H"}
      W: {$ref: "#/$defs/W"}
      g: {$ref: "#/$defs/g"}
      p: {$ref: "#/$defs/p"}
      mu: {$ref: "#/$defs/mu"}
      wall_roughness: {$ref: "#/$defs/wall_roughness"}
      density: {$ref: "#/$defs/density"}
      friction: {$ref: "#/$defs/friction"}
      landing: {$ref: "#/$defs/landing"}
      outlet_width: {$ref: "#/$defs/outlet_width"}
      neck_length: {$ref: "#/$defs/neck_length"}
      funnel_slope: {$ref: "#/$defs/funnel_slope"}
      fill_top: {$ref: "#/$defs/fill_top"}
      fill_h: {$ref: "#/$defs/fill_h"}
      fill_w: {$ref: "#/$defs/fill_w"}
      friction_region: {$ref: "#/$defs/friction_region"}
      periodic: {$ref: "#/$defs/periodic"}
  axes:
    type: object
    default: {}
    additionalProperties: false
    description: >
      Swept scene parameters (parameter -> non-empty list of values). The sweep points are the
      cartesian product of all lists. A parameter may not be both in `set` and in `axes`.
    properties:
      H: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/H"}}
      W: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/W"}}
      g: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/g"}}
      p: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/p"}}
      mu: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/mu"}}
      wall_roughness:
        {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/wall_roughness"}}
      density: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/density"}}
      friction: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/friction"}}
      landing: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/landing"}}
      outlet_width:
        {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/outlet_width"}}
      neck_length:
        {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/neck_length"}}
      funnel_slope:
        {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/funnel_slope"}}
      fill_top: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/fill_top"}}
      fill_h: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/fill_h"}}
      fill_w: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/fill_w"}}
      friction_region:
        {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/friction_region"}}
      periodic: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/periodic"}}
  outputs:
    type: array
    minItems: 1
    uniqueItems: true
    items:
      enum: [trace, summary, snapshots, entropy, spacetime]
    default: [summary]
    description: >
      Files each point writes: trace (per-step Parquet), summary (one row per seed), snapshots
      (packed npz), entropy (ensemble entropy per step), spacetime (per-row density per step).
      Aggregates (summary/stats/critical tables) need `summary`.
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
    minimum: 1
    default: 500
    description: >
      A run is jammed when particles remain and none left in its last quiet_steps steps
      (`lga run --quiet-steps`).
  precision_bits:
    type: integer
    minimum: 1
    maximum: 32
    default: 16
    description: >
      Random bits per probability: each probability is realised as t / 2**bits
      (`lga run --precision-bits`).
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

# Which parameters each scene accepts (the package defines them; `lga scenes --json`).
allOf:
  - if: {properties: {scene: {const: box}}, required: [scene]}
    then:
      properties:
        set: {propertyNames: {$ref: "#/$defs/box_parameter"}}
        axes: {propertyNames: {$ref: "#/$defs/box_parameter"}}
  - if: {properties: {scene: {const: pipe}}, required: [scene]}
    then:
      properties:
        set: {propertyNames: {$ref: "#/$defs/pipe_parameter"}}
        axes: {propertyNames: {$ref: "#/$defs/pipe_parameter"}}
  - if: {properties: {scene: {const: hopper}}, required: [scene]}
    then:
      properties:
        set: {propertyNames: {$ref: "#/$defs/hopper_parameter"}}
        axes: {propertyNames: {$ref: "#/$defs/hopper_parameter"}}
  - if: {properties: {scene: {const: jam}}, required: [scene]}
    then:
      properties:
        set: {propertyNames: {$ref: "#/$defs/jam_parameter"}}
        axes: {propertyNames: {$ref: "#/$defs/jam_parameter"}}

$defs:
  box_parameter:
    enum: [H, W, g, p, mu, wall_roughness, density, friction, landing, fill_h, fill_w, periodic]
  pipe_parameter:
    enum: [H, W, g, p, mu, wall_roughness, density, friction, landing]
  hopper_parameter:
    enum: [H, W, g, p, mu, wall_roughness, density, friction, landing,
           outlet_width, neck_length, funnel_slope, fill_top]
  jam_parameter:
    enum: [H, W, g, p, mu, wall_roughness, density, friction, landing,
           outlet_width, neck_length, funnel_slope, fill_top, friction_region]
  H:
    type: integer
    minimum: 3
    description: Grid rows, walls included (gravity points down the rows).
  W:
    type: integer
    minimum: 3
    description: Grid columns, walls included.
  g:
    type: number
    minimum: 0
    maximum: 1
    description: Gravity probability per particle and step.
  p:
    type: number
    minimum: 0
    maximum: 1
    description: Dissipation probability of a collision.
  mu:
    type: number
    minimum: 0
    maximum: 1
    description: Friction coefficient (lock probability of a compressed cell per step).
  wall_roughness:
    type: number
    minimum: 0
    maximum: 1
    description: Probability of bounce-back (else mirror deflection) at a wall.
  density:
    type: number
    minimum: 0
    maximum: 1
    description: Particles per fluid cell of the container.
  friction:
    type: boolean
    description: Whether the friction (locking) rule is on.
  landing:
    type: number
    minimum: 0
    maximum: 1
    description: >
      Rest-particle exclusion: probability that a moving particle heading into a cell with a
      resting grain stops (takes its own empty rest channel); 0 turns the rule off.
  outlet_width:
    type: integer
    minimum: 1
    description: Columns of the neck and the bottom outlet (at most W - 2).
  neck_length:
    type: integer
    minimum: 0
    description: Rows of the straight neck above the outlet (less than H - 2).
  funnel_slope:
    type: integer
    minimum: 0
    maximum: 1000
    description: Rows the funnel wall rises per column away from the neck (0 = flat floor).
  fill_top:
    type: integer
    minimum: 1
    description: First row of the initial fill (the fill reaches down to the outlet).
  fill_h:
    type: integer
    minimum: 1
    description: Rows of the initial corner fill (box).
  fill_w:
    type: integer
    minimum: 1
    description: Columns of the initial corner fill (box).
  friction_region:
    type: string
    enum: [narrow, all]
    description: Where compressed cells may lock (narrow = funnel and neck only).
  periodic:
    type: boolean
    description: Box only; wrap both ways instead of walls (W even).
