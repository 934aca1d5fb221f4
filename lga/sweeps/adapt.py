"""Error-targeted sweeps: place runs where they shrink the CI of a critical value most.

A sweep file with an ``adapt:`` block names a target instead of a grid along one axis (usually
``density``): the half-width of the 95 % confidence interval of the critical value ``rho_c`` of
``P(jam | x) = 1 / (1 + exp(-(x - rho_c) / w))``. Every combination of the sweep's other axes is
a *slice*, adapted on its own:

1. round 0 runs a coarse *backbone* (``backbone: {step, seeds}``) over ``range``;
2. after each round the slice's runs are fitted (:func:`profile_ci`); a slice stops when its
   interval's half-width is at most ``halfwidth`` in ``confirm`` successive rounds (default 1),
   or when it has ``max_runs`` runs;
3. an open slice gets new runs, placed by :func:`draws`: draws of ``(rho_c, w)`` from the
   posterior on a grid (flat in ``rho_c``, flat in ``log w``), each run at ``rho_c + w * u``
   with ``u`` uniform in [-1, 1], rounded to ``resolution``. Round 1 (the pilot) has ``batch``
   runs; every later round has the runs the Fisher information predicts are needed to reach
   the target (:func:`runs_to_target`; a fraction of them while the interval is still more
   than twice the target, and at most as many again as the slice has), at least ``batch``.

The interval is the profile-likelihood interval of ``rho_c`` (the likelihood of a sequential
design is that of a fixed design with the same runs, so it stays valid when the design depends
on the data; a bootstrap within densities assumes the densities were fixed in advance). Every
random choice comes from ``numpy.random.SeedSequence`` keyed by the master seed, the slice's
parameters and the slice's round, and every new run gets the next replicate number of its slice,
so the rounds are a pure function of the data and the master seed.

The workflow (``workflow/rules/adapt.smk``) runs a sweep's rounds in one job
(``python -m lga.sweeps.adapt drive``, :func:`drive`), with a journal of the rounds for recovery and
continuation. :func:`simulate_slice` runs the same placement and stopping logic against a
synthetic logistic truth (coverage study, benchmark).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from lga.sweeps.design import (
    INTERVAL,
    OUTCOME,
    POOL,
    SPLIT_SECONDS,
    TASK_SECONDS,
    Design,
    axis_text,
    interval_level,
)


# ---------------------------------------------------------------------------- statistics
def grouped(x, y):
    """Distinct values of ``x`` with their run counts ``n`` and jam counts ``k``."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=bool)
    xs, inv = np.unique(x, return_inverse=True)
    n = np.bincount(inv, minlength=xs.size).astype(float)
    k = np.bincount(inv, weights=y, minlength=xs.size)
    return xs, n, k


def loglik(c, s, x, n, k):
    """Log-likelihood of ``(rho_c, 1/w) = (c, s)`` for grouped counts (broadcasts c, s)."""
    from scipy import special

    t = np.asarray(s, dtype=float)[..., None] * (x - np.asarray(c, dtype=float)[..., None])
    return np.sum(k * special.log_expit(t) + (n - k) * special.log_expit(-t), axis=-1)


def _profile_s(c, x, n, k, s_max, iters=40, s0=None):
    """``max over 0 <= s <= s_max`` of :func:`loglik` for each ``c`` (an array).

    The log-likelihood is concave in ``s``, so its score is decreasing: a safeguarded Newton
    iteration (a bisection, in ``log s``, whenever the step leaves the bracket) finds the
    maximiser. Returns (profile log-likelihood, maximising s), one of each per ``c``.
    """
    from scipy import special

    c = np.atleast_1d(np.asarray(c, dtype=float))
    z = x[None, :] - c[:, None]

    def derivatives(s):
        p = special.expit(s[:, None] * z)
        return np.sum(z * (k - n * p), axis=1), -np.sum(n * z * z * p * (1.0 - p), axis=1)

    s_min = s_max * 1e-12
    lo = np.full(c.size, s_min)
    hi = np.full(c.size, float(s_max))
    top = derivatives(hi)[0] >= 0
    bottom = derivatives(lo)[0] <= 0
    s = np.sqrt(lo * hi) if s0 is None else np.clip(np.broadcast_to(s0, c.shape), s_min, s_max)
    for _ in range(iters):
        g, h = derivatives(s)
        lo = np.where(g > 0, s, lo)
        hi = np.where(g > 0, hi, s)
        step = s - g / np.where(h < 0, h, -np.inf)
        inside = (step > lo) & (step < hi)
        new = np.where(inside, step, np.sqrt(lo * hi))
        if np.all(np.abs(new - s) <= 1e-10 * s):
            s = new
            break
        s = new
    s = np.where(top, s_max, np.where(bottom, 0.0, s))
    return loglik(c, s, x, n, k) if c.size else np.array([]), s


def profile_ci(x, y, low, high, *, confidence=0.95, w_min=0.001, scale=1.0) -> dict:
    """Maximum-likelihood ``rho_c`` of the logistic and its profile-likelihood interval.

    ``x``: the runs' axis values, ``y``: jammed (bool); ``rho_c`` is searched in
    ``[low, high]`` and the width ``w = 1/s`` in ``[w_min, inf)`` (``s`` in ``[0, 1/w_min]``:
    separated data give a finite answer, the transition resolved to ``w_min``). The interval is
    ``{c : 2 (max l - max_s l(c, s)) <= chi2_1(confidence)}`` searched outward from the
    maximum; where it reaches an end of ``[low, high]`` that end is the bound (``status`` says
    ``"range"``).

    Returns a dict: ``rho_c``, ``low``, ``high``, ``halfwidth``, ``width`` (w at the maximum),
    ``status`` (``"ok"``, ``"range"``: a bound at the end of the search range, or
    ``"no-trend"``: the profile is flat), ``n_runs``, ``n_values``.
    """
    from scipy import optimize, stats

    xs, n, k = grouped(x, y)
    s_max = 1.0 / w_min
    q = stats.chi2.ppf(confidence, 1) * scale
    grid = np.unique(np.concatenate([[low, high], xs, 0.5 * (xs[1:] + xs[:-1])]))
    grid = grid[(grid >= low) & (grid <= high)]
    prof, s_grid = _profile_s(grid, xs, n, k, s_max)
    i = int(np.argmax(prof))
    s_start = max(float(s_grid[i]), s_max * 1e-9)

    def neg(c):
        return -_profile_s(np.array([c]), xs, n, k, s_max, s0=s_start)[0][0]

    a, b = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    best = optimize.minimize_scalar(neg, bounds=(a, b), method="bounded",
                                    options={"xatol": 1e-6})  # fmt: skip
    c_hat, l_max = (best.x, -best.fun) if -best.fun >= prof[i] else (grid[i], prof[i])
    w_hat = _profile_s(np.array([c_hat]), xs, n, k, s_max)[1][0]

    def excess(c):
        return 2.0 * (l_max + neg(c)) - q

    status = "ok"
    ends = []
    for side in (-1, 1):
        order = np.arange(i - 1, -1, -1) if side < 0 else np.arange(i + 1, grid.size)
        far = [j for j in order if 2.0 * (l_max - prof[j]) > q]
        if not far:
            ends.append(low if side < 0 else high)
            status = "range"
            continue
        j = far[0]
        a, b = sorted((c_hat, grid[j]))
        ends.append(optimize.brentq(excess, a, b, xtol=1e-7))
    if not np.any(2.0 * (l_max - prof) > q):
        status = "no-trend"
    lo_ci, hi_ci = min(ends[0], c_hat), max(ends[1], c_hat)
    return {
        "rho_c": float(c_hat),
        "low": float(lo_ci),
        "high": float(hi_ci),
        "halfwidth": float(0.5 * (hi_ci - lo_ci)),
        "width": float(1.0 / w_hat) if w_hat > 0 else math.inf,
        "status": status,
        "n_runs": int(n.sum()),
        "n_values": int(xs.size),
    }


def posterior_draws(x, y, design: Design, rng, size: int, fit: dict | None = None):
    """``size`` draws of ``(rho_c, w)`` from the grid posterior (flat in ``rho_c`` over the
    range, flat in ``log w`` over [resolution, range / 2]); the ``rho_c`` grid spans the
    95 % profile interval ``fit`` (computed if not given) and three times its length on either
    side (about +-12 standard errors), outside of which the posterior mass is negligible."""
    fit = fit or profile_ci(x, y, design.low, design.high, w_min=design.resolution)
    margin = 3.0 * max(fit["high"] - fit["low"], 4 * design.resolution)
    c_lo = max(design.low, fit["low"] - margin)
    c_hi = min(design.high, fit["high"] + margin)
    cs = np.linspace(c_lo, c_hi, 121)
    ws = np.geomspace(design.resolution, (design.high - design.low) / 2, 32)
    xs, n, k = grouped(x, y)
    ll = loglik(cs[:, None], 1.0 / ws[None, :], xs, n, k)
    p = np.exp(ll - ll.max()).ravel()
    cell = rng.choice(p.size, size=size, p=p / p.sum())
    ic, iw = np.unravel_index(cell, (cs.size, ws.size))
    dc = (cs[1] - cs[0]) * (rng.random(size) - 0.5)
    dlw = math.log(ws[1] / ws[0]) * (rng.random(size) - 0.5)
    return cs[ic] + dc, ws[iw] * np.exp(dlw)


def draws(x, y, design: Design, rng, size: int, fit: dict | None = None) -> np.ndarray:
    """``size`` new axis values in the order drawn: ``rho_c + w * u``, ``(rho_c, w)`` from
    :func:`posterior_draws`, ``u`` uniform in [-spread, spread], rounded to the resolution and
    clipped to the range."""
    c, w = posterior_draws(x, y, design, rng, size, fit)
    u = rng.uniform(-design.spread, design.spread, size)
    v = np.clip(c + w * u, design.low, design.high)
    return np.round(v / design.resolution) * design.resolution


def place(x, y, design: Design, rng, size: int, fit: dict | None = None) -> list[str]:
    """Axis values (canonical text) of ``size`` new runs (:func:`draws`), sorted (the order of
    the runs does not matter)."""
    v = draws(x, y, design, rng, size, fit)
    return sorted((axis_text(value, design.resolution) for value in v), key=float)


def information(x, c: float, w: float) -> np.ndarray:
    """Fisher information matrix of ``(rho_c, 1/w)`` of runs at ``x`` under the logistic
    ``(c, w)``: the sum over runs of p (1 - p) [[s^2, -s z], [-s z, z^2]], s = 1/w, z = x - c."""
    from scipy import special

    s = 1.0 / w
    z = np.asarray(x, dtype=float) - c
    p = special.expit(s * z)
    q = p * (1.0 - p)
    return np.array(
        [[s * s * q.sum(), -s * (q * z).sum()], [-s * (q * z).sum(), (q * z * z).sum()]]
    )


def runs_to_target(x, new, fit: dict, halfwidth: float, level: float) -> int:
    """Fewest of the candidate runs ``new`` (in order) that, added to the runs ``x``, bring the
    half-width of rho_c to ``halfwidth``, predicted from the Fisher information on rho_c (w
    profiled out, at the fit's (rho_c, w)): the half-width scales as information^(-1/2) from
    the fit's own half-width. ``len(new)`` when even all of them do not."""
    from scipy import special, stats

    w = fit["width"]
    if not (np.isfinite(w) and w > 0):
        return len(new)
    z = np.asarray(new, dtype=float) - fit["rho_c"]
    s = 1.0 / w
    p = special.expit(s * z)
    q = p * (1.0 - p)
    base = information(x, fit["rho_c"], w)
    now = base[0, 0] - base[0, 1] ** 2 / base[1, 1] if base[1, 1] > 0 else base[0, 0]
    if fit["halfwidth"] <= 2.0 * halfwidth:
        need = now * (fit["halfwidth"] / halfwidth) ** 2
    else:
        need = stats.chi2.ppf(level, 1) / halfwidth**2
    a = base[0, 0] + s * s * np.cumsum(q)
    b = base[0, 1] - s * np.cumsum(q * z)
    d = base[1, 1] + np.cumsum(q * z * z)
    profiled = a - b * b / np.where(d > 0, d, np.inf)
    reached = np.nonzero(profiled >= need)[0]
    return int(reached[0]) + 1 if reached.size else len(new)


def decide(history: list[dict], n_runs: int, design: Design) -> str:
    """State of a slice after its fits ``history``: ``"met"`` (the target in the last
    ``confirm`` fits), ``"max_runs"`` (out of runs), else ``"open"``."""
    last = history[-design.confirm :]
    if len(last) == design.confirm and all(h["halfwidth"] <= design.halfwidth for h in last):
        return "met"
    if n_runs >= design.max_runs:
        return "max_runs"
    return "open"


def stream(master_seed: int, key: str, slice_round: int) -> np.random.Generator:
    """The placement generator of one slice's round: from the master seed, a text key of the
    slice (its parameters) and the round number, through ``SeedSequence``."""
    digest = hashlib.sha256(f"adapt:{key}".encode()).digest()
    words = [int.from_bytes(digest[i : i + 4], "little") for i in range(0, 16, 4)]
    seq = np.random.SeedSequence(entropy=int(master_seed), spawn_key=(*words, slice_round))
    return np.random.default_rng(seq)


def next_values(x, y, history, design: Design, rng, confidence: float = 0.95) -> list[str]:
    """Axis values of a slice's next round: the backbone first, then the pilot (``batch``
    runs), then rounds of the runs :func:`runs_to_target` predicts (at least ``batch``, at
    most ``growth`` times the runs so far), all placed by :func:`draws`."""
    if not history:
        return [v for v in design.backbone for _ in range(design.seeds)]
    room = design.max_runs - len(x)
    if not design.growth or len(history) < 2:  # the pilot round (or fixed batches)
        return place(x, y, design, rng, min(design.batch, room), history[-1])
    # always POOL candidates, so the runs placed do not depend on how many are left
    # (a larger max_runs continues with the same runs) unless the cap itself binds
    pool = draws(x, y, design, rng, POOL, history[-1])
    level = interval_level(confidence, design.calibration)
    need = runs_to_target(x, pool, history[-1], design.halfwidth, level)
    size = min(need, max(design.batch, math.ceil(design.growth * len(x))))
    size = min(room, max(design.batch, size))
    return sorted((axis_text(v, design.resolution) for v in pool[:size]), key=float)


def fit_entry(x, y, design: Design, slice_round: int, confidence: float) -> dict:
    """A slice's fit after a round: :func:`profile_ci` at :func:`interval_level`."""
    level = interval_level(confidence, design.calibration)
    scale = 1.0 + design.small_sample / max(len(x), 1)
    fit = profile_ci(x, y, design.low, design.high, confidence=level,
                     w_min=design.resolution, scale=scale)  # fmt: skip
    return {"round": slice_round, "runs": int(len(x)), **fit}


# ---------------------------------------------------------------------------- synthetic
def simulate_slice(c_true, w_true, design: Design, seed: int, *, confidence=0.95):
    """Run the adaptive design on a synthetic logistic truth (Bernoulli outcomes).

    Same placement, fitting and stopping as the workflow; outcomes are drawn from
    ``P(jam | x) = 1 / (1 + exp(-(x - c_true) / w_true))`` with a generator of ``seed``.
    Returns ``(history, x, y)``: the fits after each round and all runs.
    """
    outcome_rng = np.random.default_rng([int(seed), 1])
    x = np.empty(0)
    y = np.empty(0, dtype=bool)
    history: list[dict] = []
    while True:
        if history and decide(history, len(x), design) != "open":
            return history, x, y
        rng = stream(seed, "synthetic", len(history))
        new = next_values(x, y, history, design, rng, confidence)
        new = np.array([float(v) for v in new])
        p = 1.0 / (1.0 + np.exp(-(new - c_true) / w_true))
        x = np.concatenate([x, new])
        y = np.concatenate([y, outcome_rng.random(new.size) < p])
        history.append(fit_entry(x, y, design, len(history), confidence))


# ---------------------------------------------------------------------------- rounds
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
    from lga.sweeps.points import point_name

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
    seconds = n_runs * steps * cells / 1.0e9 + 0.02 * len(points)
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
        rows.append({
            "slice": name, **sl["values"],
            "rho_c": last["rho_c"], "rho_c_low": last["low"], "rho_c_high": last["high"],
            "rho_c_halfwidth": last["halfwidth"], "rho_c_width": last["width"],
            "rho_c_status": last["status"], "rho_c_method": INTERVAL,
            "rho_c_n_runs": last["runs"], "rho_c_n_densities": last["n_values"],
            "target_halfwidth": design.halfwidth, "target_met": met,
            "max_runs": design.max_runs, "rounds": len(sl["history"]),
            "confidence": confidence,
        })  # fmt: skip
    return rows


def round_rows(plan: Mapping[str, Any], design: Design) -> list[dict]:
    """One row per slice and round: runs so far, estimate and interval after the round."""
    rows = []
    for name, sl in plan["slices"].items():
        for h in sl["history"]:
            rows.append({
                "slice": name, **sl["values"], "round": h["round"], "runs": h["runs"],
                "rho_c": h["rho_c"], "rho_c_low": h["low"], "rho_c_high": h["high"],
                "rho_c_halfwidth": h["halfwidth"], "met": h["halfwidth"] <= design.halfwidth,
                "target_halfwidth": design.halfwidth,
            })  # fmt: skip
    return rows


# ---------------------------------------------------------------------------- the driver
def run_job(plan: dict, job: int, root: str, spec: dict) -> str:
    """Run the points of task ``job`` of a round's plan; each point's files go to
    ``ROOT/POINT/`` as ``python -m lga.sweeps.batch`` writes them. A point whose files all exist is
    skipped (files are renamed into place only when complete). Returns the log lines."""
    from lga.options import RunOptions
    from lga.sim import run_scene
    from lga.sweeps.batch import report_lines, write_outputs
    from lga.sweeps.points import OUTPUT_FILES

    outputs = spec["outputs"]
    lines = []
    for run in plan["jobs"][job]:
        values = {**plan["slices"][run["slice"]]["values"], plan["axis"]: run["value"]}
        paths = {kind: Path(root) / run["point"] / OUTPUT_FILES[kind] for kind in outputs}
        if all(path.exists() for path in paths.values()):
            lines.append(f"{run['point']} (slice {run['slice']}): complete, skipped")
            continue
        opts = RunOptions(
            spec["steps"],
            list(run["seeds"]),
            spec["master_seed"],
            spec["precision_bits"],
            spec["record_every"] if "trace" in outputs else 0,
            0,
            quiet_steps=spec["quiet_steps"],
            threads=1,
        )
        t0 = time.perf_counter()
        res = run_scene(spec["scene"], {**spec["fixed"], **values}, opts)
        write_outputs(res, paths)
        lines.append(f"{run['point']} (slice {run['slice']})")
        lines += report_lines(res, time.perf_counter() - t0)
    return "\n".join(lines)


def _run_task(args):
    return run_job(*args)


def journal_key(spec: Mapping[str, Any]) -> str:
    """Digest of everything the rounds depend on besides the data and the stopping settings:
    a journal made under another key is started anew."""
    skip = ("settings", "name", "slice_order")
    keep = {key: value for key, value in spec.items() if key not in skip}
    keep["interval"] = INTERVAL
    text = json.dumps(keep, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _write_json(path: Path, value) -> None:
    from lga.io import atomic_path

    with atomic_path(path) as tmp:
        Path(tmp).write_text(json.dumps(value, indent=1, sort_keys=True) + "\n")


def round_runs(plan: Mapping[str, Any], journal: Path):
    """Every run of one round (summary rows) with its slice, the slice's round and its point."""
    import pandas as pd

    from lga.io import read_many
    from lga.sweeps.points import OUTPUT_FILES

    paths, tags = [], []
    for j, job in enumerate(plan["jobs"]):
        for run in job:
            folder = journal / f"r{plan['round']}" / f"job{j}" / run["point"]
            paths.append(folder / OUTPUT_FILES["summary"])
            tags.append((run["slice"], plan["slices"][run["slice"]]["round"], run["point"]))
    if not paths:
        return pd.DataFrame()
    frame, _, rows = read_many(paths)
    for i, column in enumerate(("slice", "round", "point")):
        values = np.array([tag[i] for tag in tags], dtype=object)
        frame.insert(i, column, np.repeat(values, rows))
    frame["round"] = frame["round"].astype(np.int64)
    return frame


def load_journal(journal: Path, key: str):
    """The rounds already run: ``(plans, data)`` of the last complete round (a plan is written
    after its data, so an existing plan marks a complete round), or ``([], None)``."""

    plans = []
    r = 0
    while (journal / f"plan{r}.json").exists():
        plan = json.loads((journal / f"plan{r}.json").read_text())
        if plan.get("key") != key:
            break
        plans.append(plan)
        r += 1
    if not plans:
        return [], None
    from lga.io import read_frame

    data = read_frame(journal / f"data{len(plans) - 1}.parquet")  # page checksums verified
    return plans, data


def drive(spec: dict, journal: str, out: Mapping[str, str], *, threads: int = 1,
          confidence: float = 0.95, n_resamples: int = 2000, seed: int = 0,
          log=print) -> dict:  # fmt: skip
    """Run an adaptive sweep's rounds until every slice has stopped; write its tables.

    ``spec``: the sweep (keys ``name``, ``scene``, ``fixed``, ``slices``, ``design`` (a
    :class:`Design` as a dict), ``steps``, ``cells``, ``master_seed``, ``precision_bits``,
    ``record_every``, ``quiet_steps``, ``outputs``, ``axes``, ``settings``, optionally
    ``slice_order``: the order of the rows of the tables). ``journal``: the
    folder of the rounds: ``plan{r}.json`` (fits, states and runs of round r),
    ``data{r}.parquet`` (every run before round r) and ``r{r}/job{j}/POINT/`` (each run's files).
    The rounds found there under the same key (:func:`journal_key`) are kept, so a run killed
    at any moment continues where it stopped, with the same result, and a changed target or
    max_runs continues from the rounds already run. ``out``: paths of the tables ``summary``,
    ``critical``, ``rounds``. Returns the last plan.
    """
    import shutil

    import pandas as pd

    from lga.io import write_table

    design = Design(**{**spec["design"], **spec["settings"]})
    key = journal_key(spec)
    folder = Path(journal)
    plans, data = load_journal(folder, key)
    if not plans and folder.exists():
        shutil.rmtree(folder)  # rounds of another design, seed or model: start anew
    common = dict(sweep=spec["name"], scene=spec["scene"], fixed=spec["fixed"],
                  slices=spec["slices"], design=design, master_seed=spec["master_seed"],
                  steps=spec["steps"], cells=spec["cells"], confidence=confidence)  # fmt: skip
    if not plans:
        plan = {**make_plan(**common, round_index=0, data=None, previous=None), "key": key}
        data = pd.DataFrame({"slice": pd.Series([], dtype=object)})
        write_table(data, folder / "data0.parquet", {"sweep": spec["name"], "round": 0})
        _write_json(folder / "plan0.json", plan)
        plans = [plan]
    else:
        log(f"resuming after round {len(plans) - 1} ({len(data)} runs)")
    pool = None
    try:
        while not finished(plans[-1], design):
            plan = plans[-1]
            r = plan["round"]
            t0 = time.perf_counter()
            tasks = [(plan, j, str(folder / f"r{r}" / f"job{j}"), spec)
                     for j in range(len(plan["jobs"]))]  # fmt: skip
            if threads > 1 and len(tasks) > 1 and pool is None:
                import multiprocessing

                pool = multiprocessing.get_context("spawn").Pool(threads)
            texts = pool.map(_run_task, tasks) if pool and len(tasks) > 1 else map(
                _run_task, tasks)  # fmt: skip
            for text in texts:
                if text:
                    log(text)
            new = round_runs(plan, folder)
            data = pd.concat([f for f in (data, new) if len(f)], ignore_index=True)
            data = data.sort_values(["slice", "round", design.axis, "seed"], kind="stable")
            data = data.reset_index(drop=True)
            nxt = {**make_plan(**common, round_index=r + 1, data=data, previous=plan),
                   "key": key}  # fmt: skip
            write_table(data, folder / f"data{r + 1}.parquet",
                        {"sweep": spec["name"], "round": r + 1})  # fmt: skip
            _write_json(folder / f"plan{r + 1}.json", nxt)
            plans.append(nxt)
            states = {name: sl["state"] for name, sl in nxt["slices"].items()}
            log(f"round {r}: {plan['runs']} runs in {time.perf_counter() - t0:.2f} s; "
                f"next {nxt['runs']} runs; slices {states}")  # fmt: skip
    finally:
        if pool is not None:
            pool.close()
            pool.join()
    write_tables(plans[-1], data, design, spec, out, confidence=confidence,
                 n_resamples=n_resamples, seed=seed)  # fmt: skip
    return plans[-1]


PEAK_NAMES = {"rho_peak": "rho_peak", "flow_peak": "flow_peak", "flow_low": "flow_peak_low",
              "flow_high": "flow_peak_high"}  # fmt: skip


def write_tables(plan, data, design: Design, spec, out, *, confidence, n_resamples, seed):
    """The sweep's tables: ``summary`` (every run, sorted by slice, the slice's round, value,
    seed), ``critical`` (one row per slice, :func:`critical_rows` and the peak-flow density of
    :func:`lga.analysis.stats.peak_flow_density`), ``rounds`` (one row per slice and round)."""
    import pandas as pd

    from lga.analysis.stats import peak_flow_density
    from lga.io import write_table

    name = spec["name"]
    meta = {"sweep": name, "adapt": {**design.placement(), **design.settings()},
            "axes": spec["axes"]}  # fmt: skip
    summary = data.copy()
    summary.insert(0, "sweep", name)
    write_table(summary, out["summary"], meta)
    crit = critical_rows(plan, design, confidence)
    for row in crit:
        runs = data[data["slice"] == row["slice"]].rename(columns={design.axis: "density"})
        peak = peak_flow_density(runs, n_resamples=n_resamples, confidence=confidence,
                                 seed=seed)  # fmt: skip
        row.update({PEAK_NAMES.get(k, f"rho_peak_{k}"): v for k, v in peak.items()})
    # the slices' axis values with the types of the run table (the plans hold canonical text)
    first = data.drop_duplicates("slice").set_index("slice")
    crit = pd.DataFrame(crit)
    rounds = pd.DataFrame(round_rows(plan, design))
    # the sweep's slice order (the product of its axes; a JSON spec may have sorted the keys)
    order = {name: i for i, name in enumerate(spec.get("slice_order", spec["slices"]))}
    for table, key in ((crit, "critical"), (rounds, "rounds")):
        table = table.sort_values("slice", key=lambda col: col.map(order), kind="stable")
        table = table.reset_index(drop=True)
        for axis in spec["axes"]:
            table[axis] = table["slice"].map(first[axis])
        table.insert(0, "sweep", name)
        write_table(table, out[key], meta)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lga.sweeps.adapt", description="Adaptive sweeps.")
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("drive", help="run an adaptive sweep's rounds and write its tables")
    run.add_argument("--spec", required=True, help="JSON of the sweep (see lga.sweeps.adapt.drive)")
    run.add_argument("--journal", required=True, help="folder of the rounds")
    for table in ("summary", "critical", "rounds"):
        run.add_argument(f"--{table}", required=True, help=f"path of the {table} table")
    run.add_argument("--threads", type=int, default=1, help="worker processes")
    run.add_argument("--confidence", type=float, default=0.95)
    run.add_argument("--n-resamples", type=int, default=2000)
    run.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    out = {"summary": args.summary, "critical": args.critical, "rounds": args.rounds}
    plan = drive(json.loads(args.spec), args.journal, out, threads=args.threads,
                 confidence=args.confidence, n_resamples=args.n_resamples, seed=args.seed,
                 log=lambda text: print(text, flush=True))  # fmt: skip
    states = {name: sl["state"] for name, sl in plan["slices"].items()}
    print(f"{plan['round']} rounds in {time.perf_counter() - t0:.2f} s; slices {states}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
