# Helpers of the adaptive sweeps (rules/adapt.smk, lga.adapt, docs/adaptive.md). ADAPTIVE
# (common.smk) holds the checked sweeps with an `adapt` block; their points are the slices.
# Rounds: checkpoint `adapt_plan` writes plan{r}.json (the fits so far, each slice's state and
# the round's runs split into jobs) and data{r}.parquet (every run of the rounds before r);
# `adapt_simulate` runs one job of a round; `adapt_final` follows the plans to the first one
# that ends the rounds under the sweep's current target and max_runs.

import json as _json

from lga.adapt import finished as adapt_finished
from lga.sweep import format_value

# Science figures from adaptive sweeps (figure -> sweep); skipped when the sweep is missing.
ADAPT_FIGURES = {"fig20": "jam_phase", "fig21": "jam_outlet_adapt"}


def adapt_choice():
    return "|".join(ADAPTIVE) or "no_adaptive_sweep"


def adapt_dir(sweep):
    return f"results/sweeps/{sweep}/rounds"


def adapt_plan_file(sweep, r):
    return f"{adapt_dir(sweep)}/plan{r}.json"


def read_plan(sweep, r):
    """The plan of round r (a checkpoint: raises until it exists, which Snakemake handles)."""
    path = checkpoints.adapt_plan.get(sweep=sweep, r=str(r)).output.plan
    with open(path) as handle:
        return _json.load(handle)


def adapt_round_dirs(sweep, r):
    """The job folders of round r (one per job of its plan)."""
    plan = read_plan(sweep, r)
    return [f"{adapt_dir(sweep)}/r{r}/job{j}" for j in range(len(plan["jobs"]))]


def adapt_plan_inputs(wildcards):
    """Round r's plan needs the plan and data of round r - 1 and the runs of that round."""
    r = int(wildcards.r)
    if r == 0:
        return {}
    sweep = wildcards.sweep
    return {
        "plan": adapt_plan_file(sweep, r - 1),
        "data": f"{adapt_dir(sweep)}/data{r - 1}.parquet",
        "runs": adapt_round_dirs(sweep, r - 1),
    }


def adapt_last_round(sweep):
    """The first round whose plan ends the rounds under the current settings."""
    design = ADAPTIVE[sweep].adapt
    r = 0
    while not adapt_finished(read_plan(sweep, r), design):
        r += 1
    return r


def adapt_final_inputs(wildcards):
    r = adapt_last_round(wildcards.sweep)
    return {
        "plan": adapt_plan_file(wildcards.sweep, r),
        "data": f"{adapt_dir(wildcards.sweep)}/data{r}.parquet",
    }


def adapt_settings_tag(sweep):
    """Folder name of the final tables under the current target and max_runs."""
    settings = ADAPTIVE[sweep].adapt.settings()
    return f"halfwidth={format_value(settings['halfwidth'])}_max_runs={settings['max_runs']}"


def adapt_final_file(sweep, table):
    return f"{adapt_dir(sweep)}/final_{adapt_settings_tag(sweep)}/{table}.parquet"


def adapt_placement(wildcards):
    """Everything a round's plan depends on besides the data (a change starts anew)."""
    sw = ADAPTIVE[wildcards.sweep]
    return {
        "scene": sw.scene,
        "fixed": sw.fixed,
        "slices": sw.points,
        "design": sw.adapt.placement(),
        "steps": sw.steps,
        "cells": sw.cells,
        "quiet_steps": sw.quiet_steps,
        "precision_bits": sw.precision_bits,
        "record_every": sw.record_every,
        "outputs": sw.outputs,
        "master_seed": config["master_seed"],
        "model": scene_model(sw.scene),
    }


def adapt_run_options(wildcards):
    """`python -m lga.adapt run --options`: the run options of the sweep, as JSON."""
    sw = ADAPTIVE[wildcards.sweep]
    options = {
        "scene": sw.scene,
        "fixed": sw.fixed,
        "steps": sw.steps,
        "master_seed": config["master_seed"],
        "precision_bits": sw.precision_bits,
        "record_every": sw.record_every,
        "quiet_steps": sw.quiet_steps,
    }
    return shlex.quote(_json.dumps(options, separators=(",", ":"), sort_keys=True))


def adapt_compare(sweep):
    """The critical table of the fixed sweep named by key `adapt/compare` (or nothing)."""
    name = ADAPTIVE[sweep].adapt.compare
    if not name:
        return []
    if name not in density_sweeps():
        raise WorkflowError(
            f"{ADAPTIVE[sweep].where}: key 'adapt/compare': '{name}' is not a fixed sweep "
            f"with a density axis and summary output (sweeps: {', '.join(density_sweeps())})"
        )
    return [f"results/sweeps/{name}/critical.parquet"]


def adapt_figures():
    return [fig for fig, name in ADAPT_FIGURES.items() if name in ADAPTIVE]


def adapt_targets():
    targets = []
    for name in ADAPTIVE:
        targets += [
            f"results/sweeps/{name}/{table}.parquet"
            for table in ("summary", "critical", "rounds")
        ]
        targets += [f"results/figures/adapt_{name}.{ext}" for ext in ("png", "pdf")]
    for fig in adapt_figures():
        targets += [f"results/figures/{fig}.{ext}" for ext in ("png", "pdf")]
    return targets


# parse time: a bad `adapt/compare` stops the workflow before any job runs
for _name in ADAPTIVE:
    adapt_compare(_name)
