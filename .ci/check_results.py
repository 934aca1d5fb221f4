"""Check a finished workflow run: figures, animations and sane aggregate tables.

Usage: python .ci/check_results.py [--results results] [--figures fig06 ...]
       [--animations box ...] [--report results/report.html]

Every sweep table under RESULTS/sweeps is checked: one summary row per run (the runs listed in
the metadata of each point), the columns the figures read, finite estimates and
low <= estimate <= high for every interval. Exits 1 and lists the problems if any.
"""

import argparse
import math
import numbers
import sys
from pathlib import Path

from lga.io import SWEEP_KEY, read_frame, read_meta

SUMMARY_COLUMNS = ["sweep", "point", "scene", "seed", "steps", "exits", "flow_rate", "jammed"]
STATS_INTERVALS = [("flow_low", "flow_mean", "flow_high"), ("jam_low", "jam_prob", "jam_high")]
STATS_COLUMNS = ["n_runs", "flow_method", "jam_method"]
CRITICAL_INTERVALS = [
    ("rho_c_low", "rho_c", "rho_c_high"),
    ("rho_peak_low", "rho_peak", "rho_peak_high"),
    ("flow_peak_low", "flow_peak", "flow_peak_high"),
]
CRITICAL_COLUMNS = ["rho_c_width", "rho_c_status", "rho_c_method", "rho_peak_method"]
WIDTH_INTERVALS = [("d_c_low", "d_c", "d_c_high")]
WIDTH_COLUMNS = ["d_c_width", "d_c_status", "d_c_method", "d_c_n_runs"]
# tau_high is inf where no run clogged (tau is then a lower bound): checked as low <= tau only
CLOG_TIME_INTERVALS = [("rate_low", "rate", "rate_high")]
CLOG_TIME_COLUMNS = ["n_runs", "n_clogs", "tau", "tau_low", "tau_high", "tau_status",
                     "gof_statistic", "gof_p_value", "weibull_shape", "gof_status"]  # fmt: skip
ROUNDS_INTERVALS = [("rho_c_low", "rho_c", "rho_c_high")]
ROUNDS_COLUMNS = ["slice", "round", "runs", "rho_c_halfwidth", "met", "target_halfwidth"]
ADAPT_COLUMNS = ["target_halfwidth", "target_met", "rounds", "rho_c_n_runs"]
TOLERANCE = 1e-9


def check_intervals(table, intervals, where):
    problems = []
    for low, estimate, high in intervals:
        for i, row in table.iterrows():
            values = (row[low], row[estimate], row[high])
            if not all(isinstance(v, numbers.Real) and math.isfinite(v) for v in values):
                problems.append(f"{where} row {i}: {low}, {estimate}, {high} not finite: {values}")
            elif not values[0] - TOLERANCE <= values[1] <= values[2] + TOLERANCE:
                problems.append(f"{where} row {i}: not {low} <= {estimate} <= {high}: {values}")
    return problems


def check_columns(table, columns, where):
    missing = [c for c in columns if c not in table.columns]
    return [f"{where}: missing columns {missing}"] if missing else []


def check_summary(path):
    table = read_frame(path)
    problems = check_columns(table, SUMMARY_COLUMNS, path)
    if problems:
        return problems
    points = read_meta(path, SWEEP_KEY).get("points", {})
    expected = sum(len(meta.get("seeds", [])) for meta in points.values())
    if expected and len(table) != expected:
        problems.append(f"{path}: {len(table)} rows, expected one per run ({expected})")
    if table.duplicated(["point", "seed"]).any():
        problems.append(f"{path}: duplicate (point, seed) rows")
    if not table["flow_rate"].between(0, math.inf).all():
        problems.append(f"{path}: negative or missing flow_rate")
    return problems


def check_stats(path):
    table = read_frame(path)
    intervals = [column for triple in STATS_INTERVALS for column in triple]
    problems = check_columns(table, intervals + STATS_COLUMNS, path)
    if problems:
        return problems
    problems += check_intervals(table, STATS_INTERVALS, path)
    if not (table["n_runs"] >= 1).all():
        problems.append(f"{path}: a point with no runs")
    if not table[["jam_low", "jam_prob", "jam_high"]].stack().between(0, 1).all():
        problems.append(f"{path}: jam probability outside [0, 1]")
    return problems


def check_fitted(path, triples, columns, need_rows=True):
    """A table of fits: its interval and other columns present, at least a row (if asked),
    every estimate inside its interval. Returns (table, problems); the table is None when
    columns are missing."""
    table = read_frame(path)
    problems = check_columns(table, [c for triple in triples for c in triple] + columns, path)
    if problems:
        return None, problems
    if need_rows and table.empty:
        return table, [f"{path}: no rows"]
    return table, check_intervals(table, triples, path)


def check_critical(path):
    return check_fitted(path, CRITICAL_INTERVALS, CRITICAL_COLUMNS)[1]


def check_discharge(path):
    """Discharge rates (Fig. 16): finite Q inside its interval, a plateau found."""
    table = read_frame(path)
    problems = check_columns(table, ["Q", "Q_low", "Q_high", "plateau_status"], path)
    return problems or check_intervals(table, [("Q_low", "Q", "Q_high")], path)


def check_kinematic(path):
    """Pipe flux and waves per point (Figs. 17-18): finite estimates inside their intervals."""
    table = read_frame(path)
    triples = [(f"{m}_low", m, f"{m}_high") for m in ("q", "velocity", "coherence", "alpha")]
    problems = check_columns(table, [c for t in triples for c in t] + ["pattern"], path)
    return problems or check_intervals(table, triples, path)


def check_beverloo(path):
    """Beverloo fits (Fig. 16): every fit carries its goodness of fit (p in [0, 1], or NaN
    without residual degrees of freedom) and whether it is rejected."""
    table = read_frame(path)
    problems = check_columns(table, ["range", "fit", "chi2", "dof", "pvalue", "rejected"], path)
    if problems:
        return problems
    for i, row in table.iterrows():
        p = row["pvalue"]
        if row["dof"] > 0 and not 0 <= p <= 1:
            problems.append(f"{path} row {i}: pvalue {p} outside [0, 1]")
    return problems


def check_plugs(path):
    """Plug and gap numbers (Fig. 20), where present: each estimate inside its interval."""
    table = read_frame(path)
    names = [m for m in ("rho_plug", "rho_gap", "c_upper", "c_lower") if m in table]
    triples = [(f"{m}_low", m, f"{m}_high") for m in names]
    rows = table.dropna(subset=names) if names else table.iloc[:0]
    return check_intervals(rows, triples, path)


def check_interplay(path):
    """Jamming and waves in one container (Fig. 24): every finite estimate inside its finite
    interval (unbounded sides are where no clog or no calm clog was seen), p-values in [0, 1]."""
    table = read_frame(path)
    problems = check_columns(table, ["quantity", "band", "estimate", "low", "high", "n",
                                     "pvalue"], path)  # fmt: skip
    if problems:
        return problems
    for i, row in table.iterrows():
        est, lo, hi = row["estimate"], row["low"], row["high"]
        if math.isfinite(est) and math.isfinite(lo) and not lo - TOLERANCE <= est:
            problems.append(f"{path} row {i} ({row['quantity']}): low {lo} > estimate {est}")
        if math.isfinite(est) and math.isfinite(hi) and not est <= hi + TOLERANCE:
            problems.append(f"{path} row {i} ({row['quantity']}): high {hi} < estimate {est}")
        p = row["pvalue"]
        if math.isfinite(p) and not 0 <= p <= 1:
            problems.append(f"{path} row {i}: pvalue {p} outside [0, 1]")
    return problems


def check_width(path):
    return check_fitted(path, WIDTH_INTERVALS, WIDTH_COLUMNS)[1]


def check_clog_time(path):
    table, problems = check_fitted(path, CLOG_TIME_INTERVALS, CLOG_TIME_COLUMNS, need_rows=False)
    if table is None:
        return problems
    for i, row in table.iterrows():
        if not (math.isfinite(row["tau_low"]) and row["tau_low"] <= row["tau"] + TOLERANCE):
            problems.append(f"{path} row {i}: not finite tau_low <= tau: {row['tau_low']}")
        if row["tau_high"] < row["tau"] - TOLERANCE:
            problems.append(f"{path} row {i}: tau_high < tau")
        if math.isinf(row["tau_high"]) and row["tau_status"] != "no-clog":
            problems.append(f"{path} row {i}: open tau interval with status {row['tau_status']}")
        if not 0 <= row["gof_p_value"] <= 1:
            problems.append(f"{path} row {i}: gof_p_value outside [0, 1]")
    if not (table["n_clogs"] <= table["n_runs"]).all():
        problems.append(f"{path}: more clogs than runs")
    return problems


def check_rounds(path):
    """An adaptive sweep (docs/adaptive.md): its rounds table, and the columns the adaptive
    sweep adds to its critical table."""
    _, problems = check_fitted(path, ROUNDS_INTERVALS, ROUNDS_COLUMNS)
    critical = Path(path).with_name("critical.parquet")
    problems += check_columns(read_frame(critical), ADAPT_COLUMNS, critical)
    return problems


def check_files(paths):
    return [f"{path}: missing or empty" for path in paths if not _nonempty(path)]


def _nonempty(path):
    path = Path(path)
    return path.is_file() and path.stat().st_size > 0


def check(results, figures, animations, report):
    results = Path(results)
    problems = []
    problems += check_files(
        [results / "figures" / f"{fig}.{ext}" for fig in figures for ext in ("png", "pdf")]
    )
    problems += check_files([results / "animations" / f"{name}.gif" for name in animations])
    if report:
        problems += check_files([report])
    checked = 0
    for check_table, name in (
        (check_summary, "summary"),
        (check_stats, "stats"),
        (check_critical, "critical"),
        (check_width, "critical_width"),
        (check_clog_time, "clog_time"),
        (check_discharge, "discharge"),
        (check_kinematic, "kinematic"),
        (check_plugs, "kinematic"),
        (check_beverloo, "beverloo"),
        (check_interplay, "interplay"),
        (check_rounds, "rounds"),
    ):
        for path in sorted((results / "sweeps").glob(f"*/{name}.parquet")):
            problems += check_table(path)
            checked += 1
    if not checked:
        problems.append(f"{results}/sweeps: no aggregate tables")
    return problems, checked


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", default="results", help="results folder")
    parser.add_argument("--figures", nargs="*", default=[], help="figures that must exist")
    parser.add_argument("--animations", nargs="*", default=[], help="GIFs that must exist")
    parser.add_argument("--report", help="report file that must exist")
    args = parser.parse_args(argv)
    problems, checked = check(args.results, args.figures, args.animations, args.report)
    for problem in problems:
        print(f"FAIL {problem}")
    print(
        f"checked {checked} tables, {len(args.figures)} figures, {len(args.animations)} "
        f"animations: {'FAILED' if problems else 'ok'}"
    )
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
