"""One point of the interplay sweeps measured in memory: jamming and density waves in one
container.

The row densities of a 400-row column at every step are too large to keep, so each run goes
straight through :mod:`lga.analysis.interplay` (docs/validation.md, "Jamming and density waves
in one container"): the outlet-region density before each clog and at random flowing times,
the clog hazard with and without a dense outlet, the compaction front of every clog, and the
waves in bands of rows at several distances from the outlet. Seeds run a few at a time
(:data:`CHUNK`, memory). How a run is measured is :class:`Measure` (the workflow's config
``studies/interplay/measure``, whose schema gives each setting's meaning).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from lga.analysis import interplay as ip
from lga.options import RunOptions
from lga.sim import run_scene

__all__ = ["CHUNK", "Measure", "PointMeasures", "measure_point", "measure_run"]

#: seeds simulated together (the row records of one 400 x 30,000 run take about 100 MB)
CHUNK = 2


@dataclass(frozen=True)
class Measure:
    """How each run of an interplay point is measured: the settings of config
    ``studies/interplay/measure`` and the container's fluid columns (``W - 2``)."""

    outlet_rows: int
    before: int
    gap: int
    controls: int
    rng_seed: int
    state_window: int
    shock_quantile: float
    settle: int
    front_threshold: float
    bands: Sequence[Sequence[int]]
    permutations: int
    columns: int


class PointMeasures(NamedTuple):
    """Everything measured of one point (:func:`measure_point`)."""

    runs: dict  #: one row per run: ``seed`` and the numbers of :func:`measure_run`
    events: dict  #: one row per window: ``seed``, ``kind``, ``value`` (its mean density)
    profiles: dict  #: the mean window per run and kind: ``seed``, ``kind``, ``lag``, ...
    triggered: dict  #: the permutation test of the pooled windows per kind
    meta: dict  #: the simulation's metadata (:attr:`lga.sim.Result.meta`)
    outlet_row: int  #: the lowest row of the container's full width


def triggered(xo, iv, before, m, rng):
    """Clog and control windows of the outlet density on the flowing stretches ``iv``."""
    # clogs after at least `before + gap` steps of flow: the window sees flow only
    events = np.array([b - 1 for a, b, c in iv if c and b - a >= before + m.gap], dtype=np.int64)
    controls = ip.random_flowing_times(iv, before + m.gap, int(m.controls), rng)
    return ip.event_windows(xo, events - m.gap, before), ip.event_windows(
        xo, controls - m.gap, before
    )


def permutation_tests(pooled, m, seed):
    """The permutation test of the point's pooled clog windows against its random ones, per
    kind (``clog``, ``late_clog``): done here, in the point's own job, rather than in the one
    table job after every point, where the tests of all points took most of its time."""
    out = {}
    for prefix in ("", "late_"):
        test = ip.triggered_test(
            pooled["value"][pooled["kind"] == f"{prefix}clog"],
            pooled["value"][pooled["kind"] == f"{prefix}random"],
            n_resamples=int(m.permutations),
            seed=seed,
        )
        out[f"{prefix}clog"] = test._asdict()
    return out


def measure_run(rho, av, steps, yb, exits, m):
    """All numbers of one run; ``rho`` (steps, rows), ``av`` its clog records."""
    iv = ip.flowing_intervals(av["last_exit_step"], av["restart_step"], steps)
    # the same stretches without their first `settle` steps: the packing a broken clog leaves
    # above the outlet has drained, so what stays is what the flowing column brings
    late = [(a + m.settle, b, c) for a, b, c in iv if b - a > m.settle]
    xo = rho[:, yb - m.outlet_rows + 1 : yb + 1].mean(axis=1)
    before = int(m.before)
    rng = np.random.default_rng(int(m.rng_seed))
    ew, cw = triggered(xo, iv, before, m, rng)
    ew_late, cw_late = triggered(xo, late, before, m, rng)
    tm = ip.trailing_mean(xo, int(m.state_window))
    flowing = np.concatenate([tm[a:b] for a, b, _ in iv]) if iv else np.empty(0)
    flowing = flowing[np.isfinite(flowing)]
    thr = float(np.quantile(flowing, m.shock_quantile)) if flowing.size else np.nan
    state = np.nan_to_num(tm, nan=-np.inf) > thr
    k_on, t_on, k_off, t_off = ip.state_hazard(state, iv)
    kl_on, tl_on, kl_off, tl_off = ip.state_hazard(state, late)
    # the compaction front and its mass-balance speed: the column's flux J per cell of width
    # (the exits per flowing step) piles up on the packing, u = -J / (rho_pack - rho_above)
    flow_steps = sum(b - a for a, b, _ in iv)
    J = exits / max(flow_steps, 1) / m.columns
    speeds, predicted = [], []
    for e, b in zip(av["last_exit_step"], av["break_step"], strict=True):
        f = ip.compaction_front(rho, int(e), int(b), yb, threshold=m.front_threshold)
        if f.status != "ok":
            continue
        h = int(f.height.max())
        pack = rho[int(e) + f.n - 1, yb - h + 1 : yb + 1].mean()
        above = rho[int(e), max(yb - h - 20, 0) : yb - h + 1].mean()
        speeds.append(f.speed)
        predicted.append(-J / (pack - above) if pack > above else np.nan)
    speeds = np.array(speeds)
    bands = [(yb - hi + 1, yb - lo + 1) for lo, hi in m.bands]
    waves = ip.band_waves(rho, bands, iv)
    row = {
        "clogs": int(sum(c for _, _, c in iv)),
        "events": int(ew.shape[0]),
        "flowing_steps": int(sum(b - a for a, b, _ in iv)),
        "event_density": float(ew.mean()) if ew.size else np.nan,
        "control_density": float(cw.mean()) if cw.size else np.nan,
        "flowing_density": float(np.mean(flowing)) if flowing.size else np.nan,
        "shock_threshold": thr,
        "clogs_on": k_on,
        "steps_on": t_on,
        "clogs_off": k_off,
        "steps_off": t_off,
        "fronts": int(speeds.size),
        "front_speed": float(np.median(speeds)) if speeds.size else np.nan,
        "front_predicted": float(np.nanmedian(predicted)) if speeds.size else np.nan,
        "flux": float(J),
        "late_clogs": int(sum(c for _, _, c in late)),
        "late_events": int(ew_late.shape[0]),
        "late_event_density": float(ew_late.mean()) if ew_late.size else np.nan,
        "late_control_density": float(cw_late.mean()) if cw_late.size else np.nan,
        "late_clogs_on": kl_on,
        "late_steps_on": tl_on,
        "late_clogs_off": kl_off,
        "late_steps_off": tl_off,
    }
    for (lo, hi), w in zip(m.bands, waves, strict=True):
        for key, value in w.items():
            row[f"{key}_{lo}_{hi}"] = value
    return row, (ew, cw, ew_late, cw_late)


def measure_point(
    scene: str,
    values: Mapping[str, str],
    steps: int,
    seeds: Sequence[int],
    master_seed: int,
    settings: Mapping,
) -> PointMeasures:
    """Simulate every seed of one point of ``scene`` with parameters ``values`` and measure
    each run with ``settings`` (the fields of :class:`Measure` but ``columns``)."""
    m = Measure(**settings, columns=int(values["W"]) - 2)  # fluid columns of the container
    seeds = list(seeds)
    rows, events, profiles = [], [], []
    meta = None
    # the row densities of every chunk in one buffer: a fresh 200 MB array per chunk costs
    # page faults (huge pages compacted on demand)
    buf = None
    for first in range(0, len(seeds), CHUNK):
        chunk = seeds[first : first + CHUNK]
        res = run_scene(
            scene,
            dict(values),
            RunOptions(steps=steps, seeds=chunk, master_seed=master_seed, spacetime=True),
        )
        meta = meta or res.meta
        fpr = res.fluid_per_row
        yb = int(np.flatnonzero(fpr == fpr.max()).max())  # lowest row of the full width
        av = res.avalanches()
        counts = res.output.rows[:, 1:]
        if buf is None or buf.shape[1:] != counts.shape[1:] or buf.shape[0] < counts.shape[0]:
            buf = np.empty(counts.shape)
        rho = np.divide(counts, np.maximum(fpr, 1)[None, None, :], out=buf[: counts.shape[0]])
        for j, seed in enumerate(res.seeds):
            sel = av["seed"] == seed
            run_av = {k: v[sel] for k, v in av.items()}
            row, windows = measure_run(rho[j], run_av, steps, yb, int(res.output.exits[j]), m)
            rows.append({"seed": int(seed), **row})
            for kind, w in zip(
                ("clog", "random", "late_clog", "late_random"), windows, strict=True
            ):
                events.append(
                    {
                        "seed": np.full(w.shape[0], seed),
                        "kind": np.full(w.shape[0], kind),
                        "value": w.mean(axis=1),
                    }
                )
                if w.size:
                    profiles.append(
                        {
                            "seed": np.full(w.shape[1], seed),
                            "kind": np.full(w.shape[1], kind),
                            "lag": np.arange(-w.shape[1], 0) - int(m.gap),
                            "density": w.mean(axis=0),
                            "count": np.full(w.shape[1], w.shape[0]),
                        }
                    )
    pooled = {k: np.concatenate([e[k] for e in events]) for k in events[0]}
    return PointMeasures(
        runs={k: np.array([r[k] for r in rows]) for k in rows[0]},
        events=pooled,
        profiles={k: np.concatenate([e[k] for e in profiles]) for k in profiles[0]},
        triggered=permutation_tests(pooled, m, master_seed),
        meta=meta,
        outlet_row=yb,
    )
