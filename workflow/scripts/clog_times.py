"""Time to the first clog of every run of a sweep, its survival function and exponential fit.

Outputs (one sweep, `results/sweeps/SWEEP/`):

* `first_clog.parquet`: one row per run: the axis columns, `point`, and the columns of
  `lga.analysis.clogging.first_clog` (`seed`, `time`, `clogged`, `end`, `initial_particles`,
  `exits_before`), plus `jammed` and `last_exit_step` of the run's summary row;
* `clog_time.parquet`: one row per point: the axis columns, `n_runs`, `n_clogs`, `n_emptied`,
  `n_end` (censored runs by reason), `n_reopened` (runs that clogged, flowed again and so do
  not end jammed, or end jammed after a later clog: first clog != last exit + 1), `tau`,
  `tau_low`, `tau_high`, `tau_status`, `tau_method`, `rate`, `rate_low`, `rate_high`,
  `exposure` (`lga.analysis.clogging.clog_time`), `gof_statistic`, `gof_p_value`, `weibull_shape`,
  `weibull_scale`, `gof_status`, `gof_method` (`lga.analysis.clogging.exponential_gof`),
  `median_clog` (median of the clogged runs' times, NaN if none), `confidence`;
* `survival.parquet`: the Kaplan-Meier curve of each point: axis columns, `time`,
  `survival`, `low`, `high`, `at_risk`, `events`, `method`, and `kind`: `start` (time 0,
  S = 1), `event` (a clog time), `end` (the last observed time, events 0: the curve holds its
  last value up to there).
"""

import logging

import numpy as np
import pandas as pd
from workflow_io import check_points, log_to, write_table

from lga.analysis.clogging import clog_time, exponential_gof, first_clog, kaplan_meier
from lga.io import read_frame


def as_number(text):
    value = float(text)
    return int(value) if value.is_integer() else value


def point_runs(trace_path, point, values, steps, quiet_steps, summary):
    runs = first_clog(read_frame(trace_path), steps, quiet_steps)
    own = summary[summary["point"] == point][["seed", "jammed", "last_exit_step"]]
    runs = runs.merge(own, on="seed", how="left", validate="one_to_one")
    for i, (axis, text) in enumerate(values.items()):
        runs.insert(i, axis, as_number(text))
    runs.insert(len(values), "point", point)
    return runs


def point_fit(runs, axes, confidence):
    """Fit row and survival rows of one point's runs (runs never at risk left out)."""
    at_risk = runs[runs["end"] != "empty-start"]
    key = {axis: runs[axis].iloc[0] for axis in axes}
    counts = runs["end"].value_counts()
    clogged = at_risk[at_risk["clogged"]]
    reopened = int((clogged["time"] != clogged["last_exit_step"] + 1).sum())
    row = {
        **key,
        "n_runs": len(at_risk),
        "n_clogs": int(counts.get("clogged", 0)),
        "n_emptied": int(counts.get("emptied", 0)),
        "n_end": int(counts.get("end", 0)),
        "n_reopened": reopened,
    }
    if at_risk.empty:
        logging.warning("%s: no run at risk (no particles)", key)
        return row, pd.DataFrame()
    times, flags = at_risk["time"].to_numpy(), at_risk["clogged"].to_numpy()
    fit = clog_time(times, flags, confidence=confidence)
    for name, value in fit._asdict().items():
        if name in ("n_runs", "n_clogs"):
            continue
        row[name if name.startswith(("tau", "rate", "exposure")) else f"tau_{name}"] = value
    gof = exponential_gof(times, flags)
    row.update(
        gof_statistic=gof.statistic,
        gof_p_value=gof.p_value,
        weibull_shape=gof.shape,
        weibull_scale=gof.scale,
        gof_status=gof.status,
        gof_method=gof.method,
        median_clog=float(np.median(clogged["time"])) if len(clogged) else np.nan,
        confidence=confidence,
    )
    km = kaplan_meier(times, flags, confidence=confidence)
    last = km.survival[-1] if km.time.size else 1.0
    last_low = km.low[-1] if km.time.size else 1.0
    last_high = km.high[-1] if km.time.size else 1.0
    curve = pd.DataFrame(
        {
            "time": np.concatenate(([0.0], km.time, [times.max()])),
            "survival": np.concatenate(([1.0], km.survival, [last])),
            "low": np.concatenate(([1.0], km.low, [last_low])),
            "high": np.concatenate(([1.0], km.high, [last_high])),
            "at_risk": np.concatenate(([len(times)], km.at_risk, [(times >= times.max()).sum()])),
            "events": np.concatenate(([0], km.events, [0])),
            "kind": ["start"] + ["event"] * km.time.size + ["end"],
        }
    )
    curve.insert(0, "method", km.method)
    for i, (axis, value) in enumerate(key.items()):
        curve.insert(i, axis, value)
    return row, curve


def main(traces, summary_path, sweep, points, steps, quiet_steps, confidence, out):
    summary = read_frame(summary_path)
    axes = list(next(iter(points.values())))
    runs = pd.concat(
        [
            point_runs(path, point, values, steps, quiet_steps, summary)
            for path, (point, values) in zip(traces, points.items(), strict=True)
        ],
        ignore_index=True,
    )
    rows, curves = [], []
    for _, group in runs.groupby("point", sort=False):
        row, curve = point_fit(group, axes, confidence)
        rows.append(row)
        curves.append(curve)
        logging.info("%s", row)
    fits = pd.DataFrame(rows).sort_values(axes, ignore_index=True)
    survival = pd.concat(curves, ignore_index=True)
    meta = {"sweep": sweep, "by": axes, "steps": steps, "quiet_steps": quiet_steps,
            "confidence": confidence}  # fmt: skip
    for table, path in ((runs, out["runs"]), (fits, out["fits"]), (survival, out["survival"])):
        table.insert(0, "sweep", sweep)
        write_table(table, path, meta)


if __name__ == "__main__":
    # `snakemake` is defined by Snakemake's script directive.
    smk = snakemake  # noqa: F821
    log_to(smk)
    check_points(smk.input.traces, smk.params.points, smk.params.expect)
    main(
        traces=list(smk.input.traces),
        summary_path=smk.input.summary,
        sweep=smk.params.sweep,
        points=dict(smk.params.points),
        steps=smk.params.steps,
        quiet_steps=smk.params.quiet_steps,
        confidence=smk.params.confidence,
        out={key: smk.output[key] for key in ("runs", "fits", "survival")},
    )
