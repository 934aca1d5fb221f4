"""The interplay study (lga.studies.interplay): one run measured on synthetic row densities with
known answers, and one small point simulated and measured."""

import numpy as np
import pytest

from lga.studies.interplay import CHUNK, Measure, measure_point, measure_run

SETTINGS = {
    "outlet_rows": 4,
    "before": 100,
    "gap": 10,
    "controls": 50,
    "rng_seed": 0,
    "state_window": 20,
    "shock_quantile": 0.75,
    "settle": 100,
    "front_threshold": 2.0,
    "bands": [[0, 10], [10, 30]],
    "permutations": 99,
}


def test_measure_run_on_known_clogs():
    # 2000 steps, rows 0..49 with the outlet region the 4 rows ending at row 45; two clogs
    # (last exits 600 and 1400, restarts 800 and 1600) each after 120 steps of a dense outlet
    steps, yb = 2000, 45
    rho = np.full((steps, 50), 0.3)
    for last in (600, 1400):
        rho[last - 120 : last + 1, yb - 3 : yb + 1] = 0.9
    av = {
        "last_exit_step": np.array([600, 1400]),
        "restart_step": np.array([800, 1600]),
        "break_step": np.array([800, 1600]),
    }
    m = Measure(**SETTINGS, columns=10)
    row, (ew, cw, ew_late, cw_late) = measure_run(rho, av, steps, yb, 3204, m)
    # flowing: [0, 601), [800, 1401), [1600, 2000)
    assert row["clogs"] == 2 and row["flowing_steps"] == 601 + 601 + 400
    assert row["events"] == 2 and ew.shape == (2, 100) and cw.shape == (50, 100)
    # the windows end `gap` steps before each last exit, inside the dense stretch
    assert row["event_density"] == pytest.approx(0.9)
    assert 0.3 <= row["control_density"] < 0.9
    assert row["flux"] == pytest.approx(3204 / 1602 / 10)
    # the late stretches start `settle` steps after each restart: both clogs stay
    assert row["late_clogs"] == 2 and row["late_events"] == 2 and ew_late.shape == (2, 100)
    assert row["late_event_density"] == pytest.approx(0.9)
    # both clogs come at a dense outlet (above the upper quartile of the flowing steps)
    assert (row["clogs_on"], row["clogs_off"]) == (2, 0)
    assert row["steps_on"] + row["steps_off"] == row["flowing_steps"]
    assert {f"velocity_{lo}_{hi}" for lo, hi in SETTINGS["bands"]} <= set(row)


def test_measure_point_one_row_per_seed():
    seeds = list(range(CHUNK + 1))  # two chunks: the second reuses the first one's buffer
    values = {
        "H": "80",
        "W": "12",
        "g": "0.2",
        "p": "0.1",
        "mu": "0.008",
        "load_ref": "0",
        "friction": "true",
        "outlet_width": "4",
        "neck_length": "4",
        "funnel_slope": "0",
        "recirculate": "true",
        "clog_steps": "50",
        "density": "0.6",
    }
    out = measure_point("jam", values, 600, seeds, 0, SETTINGS)
    assert out.runs["seed"].tolist() == seeds
    assert out.runs["clogs"].sum() > 0 and (out.runs["flux"] > 0).all()
    assert (out.runs["flowing_steps"] <= 600).all()
    assert set(np.unique(out.events["kind"])) <= {"clog", "random", "late_clog", "late_random"}
    # the windows' lags: the `before` steps ending `gap` steps before the event
    assert (np.unique(out.profiles["lag"]) == np.arange(-110, -10)).all()
    assert set(out.triggered) == {"clog", "late_clog"}
    assert out.triggered["clog"]["n_controls"] == len(seeds) * SETTINGS["controls"]
    assert out.meta["scene"] == "jam"
    assert out.outlet_row == 75  # the lowest full-width row, above the 4-row neck
