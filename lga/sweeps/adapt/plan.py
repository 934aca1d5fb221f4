"""The plan of a round of an adaptive sweep: every slice's fits so far, its state and its new
runs, split into tasks for the worker processes; and the rows of the sweep's tables.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from lga.sweeps.adapt.fit import decide, fit_entry, next_values, stream
from lga.sweeps.design import INTERVAL, Design
from lga.sweeps.jobs import POINT_SECONDS, SITE_RATE
from lga.sweeps.points import point_name

#: the summary column that is the outcome (True = jammed)
OUTCOME = "jammed"
#: a round's simulation is split into tasks of about this many seconds for the worker
#: processes of the sweep's job (estimated from runs x steps x cells at
#: lga.sweeps.jobs.SITE_RATE, plus lga.sweeps.jobs.POINT_SECONDS a point, as a sweep's jobs are)
TASK_SECONDS = 1.0
#: a round estimated to take at least this long gets at least two tasks (two cores)
SPLIT_SECONDS = 0.5


def slice_key(scene: str, fixed: Mapping[str, str], values: Mapping[str, str]) -> str:
    """Text key of a slice: its scene and every parameter it fixes (placement seed key)."""
    return json.dumps({"scene": scene, **fixed, **values}, sort_keys=True)


def make_plan(
    *,
    sweep: str,
    scene: str,
    fixed: Mapping[str, str],
    slices: Mapping[str, Mapping[str, str]],
    design: Design,
    master_seed: int,
    round_index: int,
    steps: int,
    cells: int,
    data,
    previous: dict | None,
    confidence: float = 0.95,
) -> dict:
    """The plan of round ``round_index``: every slice's fits so far, state and new runs.

    ``data``: a data frame of every run so far (columns ``slice``, ``round``, the axis,
    ``jammed``, ...) or None; ``previous``: the plan of the round before (None for round 0).
    A slice's fit history grows only in the rounds it ran, so the runs of a slice depend only on
    its own data and the stopping settings: a tighter target reopens a stopped slice after
    the rounds it ran.
    """
    plan_slices = {}
    order = []
    for name, values in slices.items():
        old = (previous or {}).get("slices", {}).get(name, {"history": []})
        history = list(old["history"])
        if data is not None and len(data):
            part = data[data["slice"] == name]
            x = part[design.axis].to_numpy(float)
            y = part[OUTCOME].to_numpy(bool)
        else:
            x, y = np.empty(0), np.empty(0, dtype=bool)
        if len(x) > (history[-1]["runs"] if history else 0):
            history.append(fit_entry(x, y, design, len(history), confidence))
        state = decide(history, len(x), design) if history else "open"
        runs = []
        if state == "open":
            rng = stream(master_seed, slice_key(scene, fixed, values), len(history))
            new = next_values(x, y, history, design, rng, confidence)
            counts: dict[str, int] = {}
            for v in new:
                counts[v] = counts.get(v, 0) + 1
            replicate = len(x)
            for v in sorted(counts, key=float):
                seeds = list(range(replicate, replicate + counts[v]))
                replicate += counts[v]
                point = point_name({**values, design.axis: v})
                runs.append({"point": point, "value": v, "seeds": seeds})
        last = history[-1] if history else None
        distance = last["halfwidth"] / design.halfwidth if last else math.inf
        order.append((-distance, name))
        plan_slices[name] = {"values": dict(values), "history": history, "state": state,
                             "round": len(history), "runs": runs}  # fmt: skip
    # open slices furthest from their target first: their points come first in the jobs
    ordered = [name for _, name in sorted(order)]
    points = [(name, run) for name in ordered for run in plan_slices[name]["runs"]]
    n_runs = sum(len(run["seeds"]) for _, run in points)
    seconds = n_runs * steps * cells / SITE_RATE + POINT_SECONDS * len(points)
    n_jobs = max(1, math.ceil(seconds / TASK_SECONDS), 2 if seconds >= SPLIT_SECONDS else 1)
    n_jobs = min(n_jobs, len(points)) if points else 0
    jobs: list[list[dict]] = [[] for _ in range(n_jobs)]
    load = [0] * n_jobs
    for name, run in points:  # greedy: each point to the job with the fewest runs so far
        j = int(np.argmin(load))
        jobs[j].append({"slice": name, **run})
        load[j] += len(run["seeds"])
    return {
        "sweep": sweep,
        "round": round_index,
        "axis": design.axis,
        "settings": design.settings(),
        "placement": design.placement(),
        "order": ordered,
        "slices": plan_slices,
        "runs": n_runs,
        "jobs": jobs,
    }


def finished(plan: Mapping[str, Any], design: Design) -> bool:
    """Whether ``plan`` ends the rounds under ``design``'s current stopping settings: it has no
    runs and was made with those settings (a changed target or max_runs asks for a round more,
    which continues from the rounds already run)."""
    return plan["runs"] == 0 and plan["settings"] == design.settings()


def critical_rows(plan: Mapping[str, Any], design: Design, confidence: float) -> list[dict]:
    """One row per slice of the final plan: the last fit, the target and whether it was met."""
    rows = []
    for name, sl in plan["slices"].items():
        last = sl["history"][-1]
        met = decide(sl["history"], last["runs"], design) == "met"
        rows.append(
            {
                "slice": name,
                **sl["values"],
                "rho_c": last["rho_c"],
                "rho_c_low": last["low"],
                "rho_c_high": last["high"],
                "rho_c_halfwidth": last["halfwidth"],
                "rho_c_width": last["width"],
                "rho_c_status": last["status"],
                "rho_c_method": INTERVAL,
                "rho_c_n_runs": last["runs"],
                "rho_c_n_densities": last["n_values"],
                "target_halfwidth": design.halfwidth,
                "target_met": met,
                "max_runs": design.max_runs,
                "rounds": len(sl["history"]),
                "confidence": confidence,
            }
        )
    return rows


def round_rows(plan: Mapping[str, Any], design: Design) -> list[dict]:
    """One row per slice and round: runs so far, estimate and interval after the round."""
    rows = []
    for name, sl in plan["slices"].items():
        for h in sl["history"]:
            rows.append(
                {
                    "slice": name,
                    **sl["values"],
                    "round": h["round"],
                    "runs": h["runs"],
                    "rho_c": h["rho_c"],
                    "rho_c_low": h["low"],
                    "rho_c_high": h["high"],
                    "rho_c_halfwidth": h["halfwidth"],
                    "met": h["halfwidth"] <= design.halfwidth,
                    "target_halfwidth": design.halfwidth,
                }
            )
    return rows
