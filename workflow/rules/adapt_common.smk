# Helpers of the adaptive sweeps (rules/adapt.smk, lga.sweeps.adapt, docs/adaptive.md). ADAPTIVE
# (common.smk) holds the checked sweeps with an `adapt` block; their points are the slices.

import json as _json

from lga.sweeps.design import INTERVAL as ADAPT_INTERVAL

# Science figures from adaptive sweeps (figure -> sweep); skipped when the sweep is missing.
ADAPT_FIGURES = {"fig22": "jam_phase", "fig23": "jam_outlet_adapt"}


def fixed_sweep_pattern():
    """Names of the sweeps that are not adaptive (the global `sweep` wildcard): the fixed
    sweeps' rules (aggregate, critical, ...) then never match an adaptive sweep's tables,
    which rules/adapt.smk makes."""
    if not ADAPTIVE:
        return NAME_PATTERN
    # not an adaptive name followed by anything but a name character ("/" in a path)
    return f"(?!(?:{'|'.join(ADAPTIVE)})(?![A-Za-z0-9_])){NAME_PATTERN}"


def adapt_choice():
    return "|".join(ADAPTIVE) or "no_adaptive_sweep"


def adapt_dir(sweep):
    """The sweep's rounds (lga.sweeps.adapt.driver.drive's journal)."""
    return f"results/sweeps/{sweep}/rounds"


def adapt_spec(wildcards):
    """`lga adapt drive --spec`: the sweep and its run options as quoted JSON.
    A change of any of it reruns the job; only a change of `settings` (target, max_runs)
    keeps the rounds already run."""
    sw = ADAPTIVE[wildcards.sweep]
    spec = {
        "name": sw.name,
        "scene": sw.scene,
        "fixed": sw.fixed,
        "slices": sw.points,
        "slice_order": list(sw.points),
        "axes": list(sw.axes),
        "design": sw.adapt.placement(),
        "settings": sw.adapt.settings(),
        "steps": sw.steps,
        "cells": sw.cells,
        "quiet_steps": sw.quiet_steps,
        "precision_bits": sw.precision_bits,
        "record_every": sw.record_every,
        "outputs": sw.outputs,
        "master_seed": config["master_seed"],
        "model": scene_model(sw.scene),
        "interval": ADAPT_INTERVAL,
    }
    return shlex.quote(_json.dumps(spec, separators=(",", ":"), sort_keys=True))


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
