"""Adaptive sweeps (lga.sweeps.adapt): the checks of an `adapt` block, the profile-likelihood interval,
the placement, the stopping rule, and the driver's rounds (deterministic, resumed after a kill,
continued after a tighter target). The coverage study is the slow test at the end
(docs/adaptive.md has its numbers)."""

import copy
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from lga.analysis.transition import fit_logistic
from lga.errors import SweepError
from lga.sweeps.adapt import driver
from lga.sweeps.adapt import fit as adapt_fit
from lga.sweeps.adapt.driver import drive
from lga.sweeps.adapt.fit import decide, profile_ci, simulate_slice
from lga.sweeps.design import Design, axis_text
from lga.sweeps.spec import expand, read_schema

from .helpers import same_file

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = read_schema(ROOT / "workflow" / "schemas" / "sweep.schema.yaml")

GOOD = {
    "scene": "jam",
    "steps": 300,
    "set": {"g": 0.2, "p": 0.1, "mu": 0.02, "friction": True, "H": 60, "W": 20},
    "adapt": {
        "axis": "density",
        "range": [0.05, 1.0],
        "halfwidth": 0.05,
        "backbone": {"step": 0.2, "seeds": 2},
        "batch": 6,
        "max_runs": 40,
    },
    "outputs": ["summary"],
}


def changed(path, value):
    sweep = copy.deepcopy(GOOD)
    *head, last = path
    target = sweep
    for key in head:
        target = target[key]
    if value is None:
        target.pop(last)
    else:
        target[last] = value
    return sweep


def test_good_block():
    sweep = expand(GOOD, SCHEMA, name="good")
    assert sweep.adapt.axis == "density" and sweep.adapt.backbone_runs == 10
    assert sweep.adapt.backbone == ["0.05", "0.25", "0.45", "0.65", "0.85"]
    assert list(sweep.points) == ["base"]


@pytest.mark.parametrize(
    ("path", "value", "names"),
    [
        (("adapt", "colour"), 1, ["adapt/colour", "allowed: axis, range"]),
        (("adapt", "backbone", "width"), 1, ["adapt/backbone/width", "allowed: step, seeds"]),
        (("adapt", "halfwidth"), 0, ["adapt/halfwidth"]),
        (("adapt", "halfwidth"), -0.01, ["adapt/halfwidth"]),
        (("adapt", "range"), [0.05, 1.2], ["adapt/range", "[0, 1]"]),
        (("adapt", "range"), [0.5, 0.2], ["adapt/range", "increasing"]),
        (("adapt", "max_runs"), 9, ["adapt/max_runs", "10 runs"]),
        (("adapt", "axis"), "outlet_width", ["adapt/axis", "real-valued"]),
        (("adapt", "batch"), None, ["adapt", "batch"]),
        (("axes",), {"density": [0.1, 0.2]}, ["adapt/axis", "also in 'axes'"]),
        (("outputs",), ["summary", "snapshots"], ["outputs", "trace"]),
        (("scene",), "pipe", ["adapt/axis", "no outlet"]),
    ],
)
def test_bad_block_one_line_naming_the_key(path, value, names):
    sweep = changed(path, value)
    if path == ("scene",):
        sweep["set"] = {"g": 0.2}
    with pytest.raises(SweepError) as err:
        expand(sweep, SCHEMA, name="bad", where="sweep file bad.yaml")
    message = str(err.value)
    assert "\n" not in message and message.startswith("sweep file bad.yaml")
    for name in names:
        assert name in message, message


def synthetic(c, w, values, reps, seed):
    rng = np.random.default_rng(seed)
    x = np.repeat(np.asarray(values, dtype=float), reps)
    y = rng.random(x.size) < 1.0 / (1.0 + np.exp(-(x - c) / w))
    return x, y


def test_profile_interval_is_the_likelihood_ratio_set():
    x, y = synthetic(0.3, 0.03, np.linspace(0.2, 0.4, 21), 20, seed=1)
    fit = profile_ci(x, y, 0.0, 1.0, w_min=0.001)
    ref = fit_logistic(x, y)
    assert fit["status"] == "ok" and ref.status == "ok"
    # the maximum is the logistic MLE of lga.analysis.stats (an independent Newton fit)
    assert fit["rho_c"] == pytest.approx(ref.rho_c, abs=1e-5)
    assert fit["width"] == pytest.approx(ref.width, rel=1e-3)
    # at each end the profile deviance is the chi-square quantile
    xs, n, k = adapt_fit.grouped(x, y)
    best = adapt_fit._profile_s(np.array([fit["rho_c"]]), xs, n, k, 1000.0)[0][0]
    for end in (fit["low"], fit["high"]):
        prof = adapt_fit._profile_s(np.array([end]), xs, n, k, 1000.0)[0][0]
        assert 2 * (best - prof) == pytest.approx(stats.chi2.ppf(0.95, 1), abs=1e-4)
    assert fit["low"] < 0.3 < fit["high"]


def test_separated_and_flat_data_give_finite_intervals():
    x = np.repeat([0.1, 0.2, 0.3, 0.4], 5)
    sep = profile_ci(x, x > 0.25, 0.0, 1.0, w_min=0.001)
    assert 0.2 <= sep["low"] <= sep["rho_c"] <= sep["high"] <= 0.3 + 0.05
    assert np.isfinite([sep["low"], sep["high"]]).all()
    flat = profile_ci(x, np.zeros(x.size, bool), 0.0, 1.0, w_min=0.001)
    assert flat["status"] == "range" and np.isfinite([flat["low"], flat["high"]]).all()
    assert flat["high"] == 1.0


def test_stopping_rule_needs_the_target_twice():
    d = Design("density", 0.05, 1.0, 0.01, 0.05, 5, 30, 300, confirm=2)
    hist = [{"halfwidth": h} for h in (0.05, 0.009)]
    assert decide(hist, 130, d) == "open"
    assert decide([*hist, {"halfwidth": 0.008}], 160, d) == "met"
    assert decide([*hist, {"halfwidth": 0.02}], 160, d) == "open"
    assert decide([*hist, {"halfwidth": 0.02}], 300, d) == "max_runs"
    # the default (predicted rounds) stops at the first round that meets it
    once = Design("density", 0.05, 1.0, 0.01, 0.05, 5, 30, 300)
    assert once.confirm == 1 and decide(hist, 130, once) == "met"
    assert decide(hist[:1], 130, once) == "open"


def test_a_narrow_interval_at_the_end_of_the_range_has_not_met_the_target():
    d = Design("density", 0.05, 0.3, 0.01, 0.05, 1, 30, 400)
    assert decide([{"halfwidth": 0.001, "status": "range"}], 100, d) == "open"
    assert decide([{"halfwidth": 0.001, "status": "no-trend"}], 400, d) == "max_runs"
    assert decide([{"halfwidth": 0.001, "status": "ok"}], 100, d) == "met"
    # a truth beyond the range: every fit sits at its end, narrow, and is never a target met
    history, x, y = simulate_slice(0.4, 0.01, d, seed=5)
    assert history[-1]["status"] == "range" and history[-1]["halfwidth"] <= d.halfwidth
    assert decide(history, len(x), d) == "max_runs" and len(x) == d.max_runs


def test_placement_is_deterministic_and_near_the_transition():
    d = Design("density", 0.05, 1.0, 0.005, 0.05, 5, 30, 3000)
    x, y = synthetic(0.24, 0.017, d.backbone, 5, seed=3)
    one = adapt_fit.place(x, y, d, adapt_fit.stream(0, "key", 1), 200)
    two = adapt_fit.place(x, y, d, adapt_fit.stream(0, "key", 1), 200)
    other = adapt_fit.place(x, y, d, adapt_fit.stream(0, "key", 2), 200)
    assert one == two and one != other
    v = np.array([float(t) for t in one])
    assert all(t == axis_text(float(t), 0.001) for t in one)
    # the backbone (0.05 steps, 5 runs each) brackets rho_c between 0.2 and 0.3 at worst
    assert np.mean((v > 0.15) & (v < 0.35)) > 0.9


def test_predicted_round_size_is_the_fisher_information_count():
    """runs_to_target against the information by hand: runs at rho_c +- w carry
    p (1 - p) / w^2 each on rho_c (p = expit(1)), nothing on w is lost to rho_c (symmetric)."""
    c, w, h = 0.25, 0.02, 0.005
    q = stats.logistic.pdf(1.0)  # p (1 - p) at one width from rho_c
    x = np.repeat([c - w, c + w], 50)
    new = np.tile([c - w, c + w], 2000)
    info_now = x.size * q / w**2
    # far from the target: the Wald count z^2 / h^2 at the interval's level
    far = {"rho_c": c, "width": w, "halfwidth": 4 * h}
    need = stats.chi2.ppf(0.97, 1) / h**2
    expected = int(np.ceil((need - info_now) / (q / w**2)))
    assert adapt_fit.runs_to_target(x, new, far, h, 0.97) in (expected, expected + 1)
    # near it: the fit's own half-width scaled as information^(-1/2)
    near = {"rho_c": c, "width": w, "halfwidth": 1.5 * h}
    expected = int(np.ceil(info_now * (1.5**2 - 1) / (q / w**2)))
    assert adapt_fit.runs_to_target(x, new, near, h, 0.97) in (expected, expected + 1)
    # runs far from rho_c carry almost nothing: the count grows accordingly
    assert adapt_fit.runs_to_target(x, new + 5 * w, near, h, 0.97) > 10 * expected
    # already there, or an unknown width: no prediction below one run / all candidates
    assert adapt_fit.runs_to_target(x, new, {**near, "halfwidth": h}, h, 0.97) == 1
    assert adapt_fit.runs_to_target(x, new, {**near, "width": np.inf}, h, 0.97) == new.size


def test_synthetic_design_reaches_its_target():
    d = Design("density", 0.05, 1.0, 0.01, 0.05, 1, 30, 3000)
    history, x, y = simulate_slice(0.24, 0.017, d, seed=5)
    assert decide(history, len(x), d) == "met"
    assert history[-1]["halfwidth"] <= 0.01 < history[-2]["halfwidth"]
    assert len(x) < 400  # a fixed 0.05 grid needs > 1000 runs for +-0.01 (docs/adaptive.md)
    # backbone, pilot, then rounds sized to the target: no more than doubling each time
    sizes = np.diff([0] + [h["runs"] for h in history])
    assert list(sizes[:2]) == [20, 30] and all(sizes[2:] <= np.cumsum(sizes)[1:-1])
    again = simulate_slice(0.24, 0.017, d, seed=5)
    assert again[0] == history and np.array_equal(again[1], x)


def test_a_larger_max_runs_places_the_same_runs():
    """The runs of a slice do not depend on max_runs until it binds: the same synthetic slice
    with max_runs 3000 and 20000 has the same fits and the same runs, round for round (a
    candidate pool sized by the runs left would change every predicted round)."""
    small = Design("density", 0.05, 1.0, 0.005, 0.05, 1, 30, 3000)
    large = Design("density", 0.05, 1.0, 0.005, 0.05, 1, 30, 20000)
    h1, x1, y1 = simulate_slice(0.24, 0.017, small, seed=7)
    h2, x2, y2 = simulate_slice(0.24, 0.017, large, seed=7)
    assert len(h1) >= 4 and len(x1) < 3000  # predicted rounds, and the cap never bound
    assert h1 == h2 and np.array_equal(x1, x2) and np.array_equal(y1, y2)


def tiny_spec(halfwidth, max_runs=40):
    sweep = expand(changed(("adapt", "halfwidth"), halfwidth), SCHEMA, name="tiny")
    design = sweep.adapt
    return {
        "name": "tiny",
        "scene": sweep.scene,
        "fixed": {key: value for key, value in sweep.fixed.items() if key != "g"},
        "slices": {"g=0.2": {"g": "0.2"}, "g=0.3": {"g": "0.3"}},
        "axes": ["g"],
        "design": design.placement(),
        "settings": {"halfwidth": halfwidth, "max_runs": max_runs},
        "steps": sweep.steps,
        "cells": sweep.cells,
        "quiet_steps": 100,
        "precision_bits": 16,
        "record_every": 1,
        "outputs": ["summary"],
        "master_seed": 0,
    }


def run_tiny(folder, spec):
    out = {t: str(folder / f"{t}.parquet") for t in ("summary", "critical", "rounds")}
    plan = drive(spec, str(folder / "rounds"), out, n_resamples=20, log=lambda text: None)
    return plan, out


def test_driver_rounds_are_deterministic_resumable_and_continue(tmp_path):
    loose, tight = tiny_spec(0.1), tiny_spec(0.03)
    # fresh run at the tight target
    fresh, out_fresh = run_tiny(tmp_path / "fresh", tight)
    crit = pd.read_parquet(out_fresh["critical"])
    assert list(crit["slice"]) == ["g=0.2", "g=0.3"]
    assert set(crit.columns) >= {
        "rho_c",
        "rho_c_low",
        "rho_c_high",
        "rho_c_n_runs",
        "target_halfwidth",
        "target_met",
        "rounds",
    }
    summary = pd.read_parquet(out_fresh["summary"])
    assert summary.groupby("slice").size().max() <= 40
    # each slice's replicate numbers are distinct: every run has a fresh seed
    assert not summary.duplicated(["slice", "density", "seed"]).any()
    assert not summary.groupby("slice")["seed"].apply(lambda s: s.duplicated().any()).any()

    # the loose target, then the tight one: the loose rounds are kept byte for byte and more
    # follow (a round's size depends on the target, so these are not the fresh run's rounds);
    # continuing a copy of the loose journal gives the same tables again
    cont = tmp_path / "cont"
    run_tiny(cont, loose)
    kept = {path.name: path.read_bytes() for path in (cont / "rounds").glob("plan*.json")}
    shutil.copytree(cont / "rounds", tmp_path / "cont2" / "rounds")
    _, out_cont = run_tiny(cont, tight)
    assert len(list((cont / "rounds").glob("plan*.json"))) > len(kept)
    assert all((cont / "rounds" / name).read_bytes() == text for name, text in kept.items())
    crit = pd.read_parquet(out_cont["critical"])
    assert ((crit["rho_c_halfwidth"] <= 0.03) == crit["target_met"]).all()
    _, out_cont2 = run_tiny(tmp_path / "cont2", tight)
    for table in out_cont:
        same_file(Path(out_cont[table]), Path(out_cont2[table]))

    # a kill: the last two rounds' plans and some run files lost; a rerun ends the same
    killed = tmp_path / "killed"
    shutil.copytree(tmp_path / "fresh" / "rounds", killed / "rounds")
    plans = sorted((killed / "rounds").glob("plan*.json"), key=lambda p: int(p.stem[4:]))
    for path in plans[-2:]:
        path.unlink()
    runs = sorted((killed / "rounds").glob("r1/job*/*/summary.parquet"))
    runs[0].unlink()
    _, out_killed = run_tiny(killed, tight)
    for table in out_fresh:
        same_file(Path(out_fresh[table]), Path(out_killed[table]))

    # another design (batch) starts anew instead of reading rounds it did not make
    other = {**tight, "design": {**tight["design"], "batch": 4}}
    plan, _ = run_tiny(killed, other)
    first = json.loads((killed / "rounds" / "plan1.json").read_text())
    assert all(len(run["seeds"]) >= 1 for job in first["jobs"] for run in job)
    assert first["key"] == driver.journal_key(other) != driver.journal_key(tight)


@pytest.fixture(scope="module")
def fresh_journal(tmp_path_factory):
    """A tiny adaptive sweep run once uninterrupted: its folder and its tables' paths."""
    folder = tmp_path_factory.mktemp("fresh")
    _, out = run_tiny(folder, tiny_spec(0.1))
    return folder, out


def resumed(fresh_journal, tmp_path, damage):
    """A copy of the fresh journal, changed by ``damage(rounds folder)``, run again: the log."""
    folder, _ = fresh_journal
    shutil.copytree(folder / "rounds", tmp_path / "rounds")
    damage(tmp_path / "rounds")
    out = {t: str(tmp_path / f"{t}.parquet") for t in ("summary", "critical", "rounds")}
    lines = []
    drive(tiny_spec(0.1), str(tmp_path / "rounds"), out, n_resamples=20, log=lines.append)
    return "\n".join(lines), out


def same_tables(fresh_journal, out):
    for table, path in fresh_journal[1].items():
        same_file(Path(path), Path(out[table]))


def last_round(rounds):
    return max(int(p.stem[4:]) for p in rounds.glob("plan*.json"))


def test_a_run_file_of_another_point_is_rerun_on_resume(fresh_journal, tmp_path):
    """A complete run file of round 2 replaced by another point's (the journal then resumed at
    round 2): it is named in the log and run again, and the tables are the uninterrupted
    run's (before, it was kept: one seed twice, all three tables different)."""

    def damage(rounds):
        for r in range(3, last_round(rounds) + 1):
            (rounds / f"plan{r}.json").unlink()
            (rounds / f"data{r}.parquet").unlink()
        files = sorted(rounds.glob("r2/job*/*/summary.parquet"))
        shutil.copy(files[0], files[1])

    log, out = resumed(fresh_journal, tmp_path, damage)
    same_tables(fresh_journal, out)
    assert "is 0.058 in the file" in log and "; run again" in log


@pytest.mark.parametrize("how", ["missing", "truncated"])
def test_a_damaged_last_data_file_reruns_its_round(fresh_journal, tmp_path, how):
    """The journal's last data file missing or damaged: the journal ends before its plan and
    that round reruns (before: FileNotFoundError or 'damaged Parquet file' on every rerun,
    until the plan was deleted too)."""

    def damage(rounds):
        path = rounds / f"data{last_round(rounds)}.parquet"
        if how == "missing":
            path.unlink()
        else:
            path.write_bytes(path.read_bytes()[:200])

    log, out = resumed(fresh_journal, tmp_path, damage)
    assert "parquet is missing or damaged" in log and "the journal ends before round" in log
    same_tables(fresh_journal, out)


def test_a_torn_plan_ends_the_journal_before_it(fresh_journal, tmp_path):
    """A plan cut in the middle (not JSON): the journal ends before it, no JSONDecodeError."""

    def damage(rounds):
        path = rounds / f"plan{last_round(rounds) - 1}.json"
        path.write_text(path.read_text()[:300])

    log, out = resumed(fresh_journal, tmp_path, damage)
    assert "cannot be read" in log and len(log.splitlines()) >= 1
    same_tables(fresh_journal, out)


def test_a_hand_edited_plan_fails_its_digest_and_steers_nothing(fresh_journal, tmp_path):
    """A plan edited by hand (valid JSON, another density for a run) fails its digest: the
    journal ends before it with a one-line note, and the rounds are the uninterrupted run's
    (before, the edited plan steered the remaining rounds)."""
    r = []

    def damage(rounds):
        r.append(last_round(rounds) - 1)
        for name in (f"plan{r[0] + 1}.json", f"data{r[0] + 1}.parquet"):  # killed after plan r
            (rounds / name).unlink()
        path = rounds / f"plan{r[0]}.json"
        plan = json.loads(path.read_text())
        run = plan["jobs"][0][0]
        run["point"] = run["point"].replace(f"density={run['value']}", "density=0.999")
        run["value"] = "0.999"
        path.write_text(json.dumps(plan, indent=1, sort_keys=True) + "\n")

    log, out = resumed(fresh_journal, tmp_path, damage)
    same_tables(fresh_journal, out)
    note = [line for line in log.splitlines() if "digest" in line]
    assert note == [
        f"journal {tmp_path / 'rounds'}: plan{r[0]}.json does not match its digest (torn or "
        f"changed by hand); the journal ends before round {r[0]}"
    ]


#: first seed of the coverage test's designs: the coverage study that fitted the small-sample
#: factor (benchmarks/adaptive.py) used seeds from 10,000, so these streams are fresh
FRESH_SEEDS = 2_000_000


@pytest.mark.slow
@pytest.mark.parametrize(
    ("truth", "reps", "low", "high"),
    [((0.253, 0.025), 1000, 0.93, 0.97), ((0.24, 0.017), 500, 0.922, 0.978)],
    ids=["the twin's truth", "a narrower truth"],
)
def test_coverage_of_the_adaptive_design(truth, reps, low, high):
    """Coverage study on fresh seeds: adaptive designs on a synthetic logistic truth.

    The design is the twin of Fig. 13 (backbone 0.05 x 1, pilot of 30, predicted rounds,
    resolution 0.005, target +-0.005, met once, the 95 % profile interval with its small-sample
    factor 1 + 45 / runs). The factor was fitted at the first truth (the twin's transition,
    rho_c = 0.253, w = 0.025, docs/adaptive.md) on other seeds; the second (rho_c = 0.24,
    w = 0.017) is a third narrower. The coverage must be near 0.95 on both sides: too narrow an
    interval fails the lower bound, too wide a one the upper. Each bound is 2.9 binomial standard
    deviations from 0.95 (1000 designs: [0.93, 0.97]; 500: [0.922, 0.978]), so a true coverage of
    0.95 falls outside with probability 0.2 % on each side.
    """
    d = Design("density", 0.05, 1.0, 0.005, 0.05, 1, 30, 3000, resolution=0.005)
    hits = []
    for seed in range(reps):
        history, _, _ = simulate_slice(*truth, d, seed=FRESH_SEEDS + seed)
        hits.append(history[-1]["low"] <= truth[0] <= history[-1]["high"])
    assert low <= np.mean(hits) <= high, np.mean(hits)


def test_workflow_refuses_a_bad_block_before_any_job(tmp_path):
    from .test_workflow import dry_run_error, make_workflow

    make_workflow(tmp_path, {"bad": changed(("adapt", "max_runs"), 5)})
    message = dry_run_error(tmp_path)
    assert "bad.yaml" in message and "adapt/max_runs" in message


def test_workflow_runs_an_adaptive_sweep_and_reruns_nothing(tmp_path):
    from .test_workflow import make_workflow, snakemake

    make_workflow(tmp_path, {"tiny": changed(("adapt", "halfwidth"), 0.1)})
    first = snakemake(tmp_path, "-j2", "results/sweeps/tiny/critical.parquet")
    assert first.returncode == 0, first.stderr[-3000:]
    crit = pd.read_parquet(tmp_path / "results/sweeps/tiny/critical.parquet")
    assert crit["rho_c_low"].iloc[0] <= crit["rho_c"].iloc[0] <= crit["rho_c_high"].iloc[0]
    again = snakemake(tmp_path, "-n", "--cores", "1", "results/sweeps/tiny/critical.parquet")
    assert "Nothing to be done" in again.stdout + again.stderr


def test_a_sigterm_during_the_adaptive_job_leaves_no_stale_figure(tmp_path):
    """SIGTERM to the workflow (its process group, as a scheduler sends it) while a rerun of
    the adaptive job (a tighter target) runs: Snakemake removes the job's tables, and the
    figure drawn from the old tables must not be taken for up to date (before: the next run
    of the figure said "Nothing to be done"); the job removes it when it starts."""
    from .test_workflow import make_workflow, snakemake

    make_workflow(tmp_path, {"tiny": changed(("adapt", "halfwidth"), 0.1)})
    figure = "results/figures/adapt_tiny.png"
    first = snakemake(tmp_path, "-j2", figure)
    assert first.returncode == 0, first.stderr[-3000:]
    path = tmp_path / "config" / "sweeps" / "tiny.yaml"
    path.write_text(path.read_text().replace("halfwidth: 0.1", "halfwidth: 0.04"))
    log = tmp_path / "results" / "logs" / "adapt" / "tiny.log"
    log.unlink()
    proc = subprocess.Popen(
        [sys.executable, "-m", "snakemake", "--workflow-profile", "none", "-j2", figure],
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    deadline = time.monotonic() + 300
    while not log.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    assert proc.poll() is None, "the workflow ended before the adaptive job started"
    os.killpg(proc.pid, signal.SIGTERM)  # the job has just started: it is still running
    proc.wait(timeout=300)
    again = snakemake(tmp_path, "-n", "--cores", "1", figure)
    text = again.stdout + again.stderr
    assert "Nothing to be done" not in text and "adapt_figure" in text


def test_the_workflow_start_does_not_import_scipy_stats():
    """workflow/rules/adapt_common.smk imports lga.sweeps.design on every `snakemake` start for
    its constants, and the adaptive job's worker processes import lga.sweeps.adapt.driver to run
    their points; SciPy's stats and optimize (about 1 s) wait until a fit needs them."""
    code = (
        "import sys, lga.sweeps.design, lga.sweeps.adapt.driver; "
        "bad = [m for m in ('scipy.stats', 'scipy.optimize') if m in sys.modules]; "
        "print(bad); sys.exit(1 if bad else 0)"
    )
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
