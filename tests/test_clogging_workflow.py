"""The clogging tables of the workflow (lga.analysis.clogging.critical_width_table and
workflow/scripts/clog_times.py) on synthetic summaries and traces with known answers, and the
clogging sweep files."""

import importlib
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lga.analysis.clogging import critical_width_table
from lga.io import write_parquet
from lga.sweeps.spec import load_sweeps, merge, read_schema, read_yaml

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def script(monkeypatch):
    """Import a workflow script as a module (they import their helper workflow_io as Snakemake
    runs them, from their own folder); the folder leaves sys.path after the test."""
    monkeypatch.syspath_prepend(str(ROOT / "workflow" / "scripts"))
    return importlib.import_module


def test_width_table_one_row_per_density_with_brackets():
    # density 0.1: jams at D <= 3, flows at D >= 5, mixed at 4 (an interior fit); density 0.3:
    # every run jams (D_c at or above the widest outlet: the bracket [12, W - 2 = 24])
    rows = []
    for rho in (0.1, 0.3):
        for d in (2, 3, 4, 5, 6, 12):
            for seed in range(10):
                jam = rho == 0.3 or d <= 3 or (d == 4 and seed < 5)
                rows.append({"density": rho, "outlet_width": d, "W": 26, "jammed": jam})
    table = critical_width_table(pd.DataFrame(rows), ["density"], 0.95, 200, 0)
    assert table["density"].tolist() == [0.1, 0.3]
    low, mid = table.iloc[0], table.iloc[1]
    assert low["d_c_status"] == "quasi-separated" and low["d_c"] == pytest.approx(4.0)
    assert (low["d_c_low"], low["d_c_high"]) == pytest.approx((3.0, 5.0))
    assert mid["d_c_status"] == "all-jammed"
    assert (mid["d_c"], mid["d_c_low"], mid["d_c_high"]) == pytest.approx((12, 12, 24))
    assert (table["d_c_upper"] == 24).all() and (table["d_c_n_runs"] == 60).all()


def trace_of(seed, outflow, initial):
    outflow = np.asarray(outflow, dtype=np.int64)
    return pd.DataFrame(
        {
            "seed": seed,
            "step": np.arange(1, outflow.size + 1),
            "outflow": outflow,
            "particles": initial - np.cumsum(outflow),
            "moving": 0,
        }
    )


def test_clog_times_tables(tmp_path, script):
    clog_times = script("clog_times")
    # two points, 60 steps, quiet 10. Point a: 4 runs clog at steps 11, 21, 31, 41 (exits
    # every step before); one empties at step 5. Point b: no run clogs (exits to the end).
    steps, quiet = 60, 10
    points = {"outlet_width=3": {"outlet_width": "3"}, "outlet_width=9": {"outlet_width": "9"}}
    a = [trace_of(s, [1] * (10 * (s + 1)) + [0] * 5, 100) for s in range(4)]
    a.append(trace_of(4, [1] * 5, 5))
    b = [trace_of(s, [1] * steps, 100) for s in range(3)]
    traces, summary = [], []
    for point, runs in zip(points, (a, b), strict=True):
        path = tmp_path / f"{point}.parquet"
        write_parquet(pd.concat(runs, ignore_index=True), path, {})  # as lga run writes
        traces.append(path)
        for run in runs:
            exits = run["step"][run["outflow"] > 0]
            last = int(exits.max())
            left = int(run["particles"].iloc[-1])
            summary.append(
                {
                    "point": point,
                    "seed": int(run["seed"].iloc[0]),
                    "last_exit_step": last,
                    "jammed": left > 0 and steps - last >= quiet,
                }
            )
    write_parquet(pd.DataFrame(summary), tmp_path / "summary.parquet", {})
    out = {key: tmp_path / f"{key}.parquet" for key in ("runs", "fits", "survival")}
    clog_times.main(traces, tmp_path / "summary.parquet", "s", points, steps, quiet, 0.95, out)

    runs = pd.read_parquet(out["runs"])
    assert len(runs) == 8 and runs["outlet_width"].tolist() == [3] * 5 + [9] * 3
    assert runs["time"].tolist() == [11, 21, 31, 41, 5, 51, 51, 51]
    assert runs["end"].tolist() == ["clogged"] * 4 + ["emptied"] + ["end"] * 3

    fits = pd.read_parquet(out["fits"]).set_index("outlet_width")
    fa, fb = fits.loc[3], fits.loc[9]
    assert (fa["n_runs"], fa["n_clogs"], fa["n_emptied"], fa["n_reopened"]) == (5, 4, 1, 0)
    assert fa["tau"] == pytest.approx((11 + 21 + 31 + 41 + 5) / 4)  # time at risk / clogs
    assert fa["tau_status"] == "ok" and fa["tau_low"] < fa["tau"] < fa["tau_high"]
    assert fa["gof_status"] == "ok" and 0 <= fa["gof_p_value"] <= 1
    assert fa["median_clog"] == 26
    assert fb["tau_status"] == "no-clog" and math.isinf(fb["tau_high"])
    assert fb["tau"] == pytest.approx(2 * 3 * 51 / 7.377758908227873)  # 2T / chi2_0.975(2)
    assert fb["gof_status"] == "too-few-clogs" and math.isnan(fb["median_clog"])

    surv = pd.read_parquet(out["survival"])
    sa = surv[surv["outlet_width"] == 3]
    assert sa["kind"].tolist() == ["start"] + ["event"] * 4 + ["end"]
    # the run that emptied at step 5 leaves the risk set before the first clog (step 11)
    assert sa["survival"].tolist() == pytest.approx([1, 3 / 4, 1 / 2, 1 / 4, 0, 0])
    assert sa["at_risk"].tolist() == [5, 4, 3, 2, 1, 1]
    sb = surv[surv["outlet_width"] == 9]
    assert sb["kind"].tolist() == ["start", "end"] and sb["survival"].tolist() == [1, 1]
    assert sb["method"].iloc[0] == "no-events"


def test_clogging_sweep_and_its_ci_override_expand():
    schema = read_schema(ROOT / "workflow" / "schemas" / "sweep.schema.yaml")
    ci = read_yaml(ROOT / "config" / "ci.yaml")["sweep_overrides"]["clog_width"]
    for override in (None, ci):
        sweeps = load_sweeps(
            ROOT / "config" / "sweeps", schema, {"clog_width": override} if override else {}
        )
        sweep = sweeps["clog_width"]
        assert sweep.record_every == 1 and {"summary", "trace"} <= set(sweep.outputs)
        assert set(sweep.axes) == {"outlet_width", "density"}
        assert int(sweep.fixed["W"]) - 2 >= max(int(d) for d in sweep.axes["outlet_width"]) + 12
    full = merge(read_yaml(ROOT / "config" / "sweeps" / "clog_width.yaml"), {})
    assert full["axes"]["outlet_width"] == list(range(2, 13)) and len(full["axes"]["density"]) >= 5
    assert (full["seeds"], full["steps"]) == (30, 5000)
