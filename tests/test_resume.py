"""An interrupted sweep resumes with a plain rerun and gives the same tables as an uninterrupted
run; the same sweep in two directories gives identical tables; no partial file is accepted.
A killed chunk job (several points in one process) reruns whole."""

import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pyarrow.parquet as pq
import pytest

from .test_workflow import ROOT, TINY_JAM, importable, make_workflow

pytestmark = pytest.mark.skipif(
    not (importable("snakemake") and importable("lga.cli")), reason="needs snakemake and lga"
)

SWEEP = {**TINY_JAM, "steps": 2000, "seeds": 3, "axes": {"density": [0.1, 0.2, 0.3, 0.5, 0.7]},
         "outputs": ["summary", "trace"]}  # fmt: skip


def start(folder, *args):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(ROOT / ".numba_cache")}
    return subprocess.Popen(
        [sys.executable, "-m", "snakemake", "--workflow-profile", "none", *args], cwd=folder,
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True,
    )  # fmt: skip


def tables(folder):
    sweep = folder / "results" / "sweeps" / "tiny"
    return {name: pd.read_parquet(sweep / f"{name}.parquet") for name in ("summary", "stats")}


# one job per point (lga run), and chunks of points (lga.batch: `auto` gives 2 points a job here)
@pytest.mark.parametrize("per_job", [1, "auto"])
def test_killed_workflow_resumes_to_the_same_result(tmp_path, per_job):
    whole, broken = tmp_path / "whole", tmp_path / "broken"
    whole.mkdir()
    broken.mkdir()
    sweep = {**SWEEP, "points_per_job": per_job}
    make_workflow(whole, {"tiny": sweep})
    make_workflow(broken, {"tiny": sweep})
    assert start(whole, "-j1").wait(timeout=600) == 0

    proc = start(broken, "-j1")
    points = broken / "results" / "sweeps" / "tiny"
    deadline = time.time() + 300
    while time.time() < deadline:
        done = list(points.glob("density=*/summary.parquet"))
        if len(done) >= 2:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # a hard crash: no clean-up by snakemake
    proc.wait()
    assert not (points / "summary.parquet").exists(), "killed too late to test resuming"
    # every file that carries a final name is complete and readable
    for f in points.rglob("*.parquet"):
        pq.read_table(f)
    # a job killed while writing leaves only a hidden temporary ".NAME.XXXX.part" file
    for f in points.rglob("*"):
        if f.is_file() and f.suffix != ".parquet":
            assert f.name.startswith(".") and f.suffix == ".part", f

    assert start(broken, "--unlock", "-j1").wait(timeout=120) == 0
    resumed = start(broken, "-j1", "--rerun-incomplete")
    out = resumed.communicate(timeout=600)[0].decode()
    assert resumed.returncode == 0, out[-3000:]
    a, b = tables(whole), tables(broken)
    for name in a:
        assert a[name].equals(b[name]), name
    # per-point traces too: identical bytes of content
    for f in (whole / "results" / "sweeps" / "tiny").glob("density=*/trace.parquet"):
        g = broken / f.relative_to(whole)
        assert pq.read_table(f).equals(pq.read_table(g))
