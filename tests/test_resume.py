"""Workflow runs of one small sweep, compared file by file with one reference run:

- chunks of points in one job (``points_per_job: 3``, through ``lga batch``) give the same files
  as one ``lga run`` job per point;
- an interrupted sweep (a hard kill, no clean-up) resumes with a plain rerun and gives the same
  tables and traces as the uninterrupted run, with one job per point and with chunks (a killed
  chunk job reruns whole; with manifests it reruns only its unfinished points); no partial
  file is ever accepted;
- with chunk manifests (sweep key ``manifests``, large sweeps) the same files, and a changed
  point reruns only its own chunk and, in it, only itself.

The reference run starts in the background when the first test asks for it and runs next to
that test's own workflow (the machine has two cores); every test waits for it before comparing.
"""

import json
import os
import re
import signal
import subprocess
import sys
import time

import pandas as pd
import pyarrow.parquet as pq
import pytest
import yaml

from lga.sweeps.batch import RECORD
from lga.sweeps.jobs import chunk_index

from .helpers import default_sigint, same_file
from .test_workflow import TINY_JAM, importable, make_workflow

pytestmark = pytest.mark.skipif(
    not (importable("snakemake") and importable("lga.cli")), reason="needs snakemake and lga"
)

SWEEP = {**TINY_JAM, "steps": 2000, "seeds": 3, "axes": {"density": [0.1, 0.2, 0.3, 0.5, 0.7]},
         "outputs": ["summary", "trace", "snapshots"], "snapshot_every": 500}  # fmt: skip


def start(folder, *args):
    return subprocess.Popen(
        [sys.executable, "-m", "snakemake", "--workflow-profile", "none", *args],
        cwd=folder,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        start_new_session=True,
        preexec_fn=default_sigint,
    )


def finish(proc, timeout=600):
    out = proc.communicate(timeout=timeout)[0].decode()
    assert proc.returncode == 0, out[-3000:]
    return out


def results(folder):
    return folder / "results" / "sweeps" / "tiny"


def files(folder):
    """The sweep's result files, without the records and manifests of a sweep with manifests."""
    found = [p.relative_to(results(folder)) for p in results(folder).rglob("*") if p.is_file()]
    return sorted(p for p in found if p.name != RECORD and p.parts[0] != "chunks")


class Reference:
    """The sweep run once, one job per point, uninterrupted; :meth:`folder` waits for it."""

    def __init__(self, folder):
        self._folder = folder
        make_workflow(folder, {"tiny": {**SWEEP, "points_per_job": 1}})
        self.plan = finish(start(folder, "-n", "--cores", "1", "--quiet", "rules"))
        self._proc = start(folder, "-j1")
        self._done = False

    def folder(self):
        if not self._done:
            finish(self._proc)
            self._done = True
            assert "Nothing to be done" in finish(start(self._folder, "-n", "--cores", "1"))
        return self._folder

    def stop(self):
        if self._proc.poll() is None:
            os.killpg(self._proc.pid, signal.SIGKILL)
            self._proc.wait()


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    ref = Reference(tmp_path_factory.mktemp("reference"))
    yield ref
    ref.stop()


def test_chunked_workflow_gives_the_same_files(tmp_path, reference):
    """points_per_job 3 (chunk jobs through lga batch) and 1 (lga run per point): same files."""
    make_workflow(tmp_path, {"tiny": {**SWEEP, "points_per_job": 3}})
    dry = start(tmp_path, "-n", "--cores", "1", "--quiet", "rules")
    assert "simulate_tiny_chunk" in finish(dry)
    assert "simulate_tiny " in reference.plan  # the reference: one `lga run` job per point
    finish(start(tmp_path, "-j1"))
    assert "Nothing to be done" in finish(start(tmp_path, "-n", "--cores", "1"))
    ref = reference.folder()
    assert files(tmp_path) == files(ref)
    for rel in files(ref):
        if rel.parent.name != "":  # per-point files; the aggregate tables are compared below
            same_file(results(ref) / rel, results(tmp_path) / rel)
    for table in ("summary.parquet", "stats.parquet"):
        assert pq.read_table(results(ref) / table).equals(pq.read_table(results(tmp_path) / table))
    logs = tmp_path / "results" / "logs" / "simulate" / "tiny"
    assert sorted(p.name for p in logs.iterdir()) == ["chunk0.log", "chunk1.log"]


def simulated(folder):
    """Points simulated by the chunk jobs of a sweep with manifests, from their logs."""
    logs = folder / "results" / "logs" / "simulate" / "tiny"
    return sorted(
        line
        for log in logs.glob("chunk*.log")
        for line in log.read_text().splitlines()
        if line.startswith("density=")
    )


def test_manifest_workflow_gives_the_same_files_and_reruns_one_point(tmp_path, reference):
    """manifests: true (chunks of 2 points, 4 hashed chunks): the same per-point files and
    tables as one `lga run` per point; replacing one axis value reruns the chunks of the old
    and the new point only, which simulate the new point only."""
    sweep = {**SWEEP, "points_per_job": 2, "manifests": True}
    make_workflow(tmp_path, {"tiny": sweep})
    plan = finish(start(tmp_path, "-n", "--cores", "1", "--quiet", "rules"))
    assert "simulate_tiny " in plan and "simulate_tiny_chunk" not in plan
    finish(start(tmp_path, "-j2"))
    assert "Nothing to be done" in finish(start(tmp_path, "-n", "--cores", "1"))
    assert simulated(tmp_path) == [f"density={d}" for d in ("0.1", "0.2", "0.3", "0.5", "0.7")]
    ref = reference.folder()
    assert files(tmp_path) == files(ref)
    for rel in files(ref):
        if rel.parent.name != "":
            same_file(results(ref) / rel, results(tmp_path) / rel)
    for table in ("summary.parquet", "stats.parquet"):
        assert pq.read_table(results(ref) / table).equals(pq.read_table(results(tmp_path) / table))

    stamps = {p: p.stat().st_mtime_ns for p in results(tmp_path).glob("density=*/*.parquet")}
    new = ["0.1", "0.2", "0.3", "0.5", "0.6"]
    changed = {**sweep, "axes": {"density": [float(d) for d in new]}}
    (tmp_path / "config" / "sweeps" / "tiny.yaml").write_text(yaml.safe_dump(changed))
    plan = finish(start(tmp_path, "-n", "--cores", "1", "--quiet", "rules"))
    # 5 points, 2 a job: 3 jobs -> 4 chunks; the chunk that gains 0.6 reruns, and the one that
    # loses 0.7 unless it is left empty (then it is no longer a job)
    occupied = {chunk_index(f"density={d}", 4) for d in new}
    rerun = {chunk_index("density=0.6", 4)} | ({chunk_index("density=0.7", 4)} & occupied)
    assert re.search(rf"^simulate_tiny\s+{len(rerun)}$", plan, re.M), plan
    finish(start(tmp_path, "-j2"))
    logs = tmp_path / "results" / "logs" / "simulate" / "tiny"
    ran = [
        line
        for i in sorted(rerun)
        for line in (logs / f"chunk{i}.log").read_text().split("\n")
        if line.startswith("density=")
    ]
    assert ran == ["density=0.6"]
    for path, stamp in stamps.items():
        assert path.stat().st_mtime_ns == stamp, path  # untouched (0.7's too: no longer used)
    summary = pd.read_parquet(results(tmp_path) / "summary.parquet")
    assert sorted(summary["density"].unique()) == [0.1, 0.2, 0.3, 0.5, 0.6]
    assert "Nothing to be done" in finish(start(tmp_path, "-n", "--cores", "1"))


# one job per point (lga run), chunks of points (lga batch: `auto` gives 2 points a job here),
# and chunks with manifests; the fast suite kills the last (it shares the chunk jobs of the
# second), the slow suite all three
@pytest.mark.parametrize(
    "per_job",
    [pytest.param(1, marks=pytest.mark.slow), pytest.param("auto", marks=pytest.mark.slow),
     "manifests"],
)  # fmt: skip
def test_killed_workflow_resumes_to_the_same_result(tmp_path, reference, per_job):
    keys = {"points_per_job": 2, "manifests": True} if per_job == "manifests" else {}
    make_workflow(tmp_path, {"tiny": {**SWEEP, "points_per_job": per_job, **keys}})
    proc = start(tmp_path, "-j1")
    points = results(tmp_path)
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
    for f in points.rglob("*.json"):  # records and manifests (with manifests)
        assert f.name == RECORD or f.parent.name == "chunks", f
        json.loads(f.read_text())
    # a job killed while writing leaves only a hidden temporary ".NAME.XXXX.part" file
    for f in points.rglob("*"):
        if f.is_file() and f.suffix not in (".parquet", ".npz", ".json"):
            assert f.name.startswith(".") and f.suffix == ".part", f

    finish(start(tmp_path, "--unlock", "-j1"), timeout=120)
    finish(start(tmp_path, "-j2", "--rerun-incomplete"))
    ref = reference.folder()
    for name in ("summary", "stats"):
        a = pd.read_parquet(results(ref) / f"{name}.parquet")
        b = pd.read_parquet(points / f"{name}.parquet")
        assert a.equals(b), name
    # per-point files too: identical content
    assert files(tmp_path) == files(ref)
    for rel in files(ref):
        if rel.parent.name != "":
            same_file(results(ref) / rel, points / rel)


def test_ctrl_c_then_a_plain_rerun(tmp_path):
    """Ctrl-C (SIGINT to the process group, as a terminal sends it) while a chunk job has
    written some of its points: the job removes them, so a plain rerun (no
    --rerun-incomplete, no --unlock) resumes instead of stopping with IncompleteFilesException.
    The periodic pipe never stops early, so each point takes a while (about 2 s); with 8 points
    the job still has most of them to run when the signal arrives, even on a loaded machine."""
    values = [0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45]
    sweep = {"scene": "pipe", "steps": 200_000, "seeds": 2, "set": {"H": 64, "W": 16},
             "axes": {"density": values}, "points_per_job": 8,
             "outputs": ["summary"]}  # fmt: skip
    make_workflow(tmp_path, {"tiny": sweep})
    proc = start(tmp_path, "-j1")
    points = results(tmp_path)
    deadline = time.time() + 300
    while time.time() < deadline and not list(points.glob("density=*/summary.parquet")):
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGINT)
    out = proc.communicate(timeout=300)[0].decode()
    assert proc.returncode != 0 and not (points / "summary.parquet").exists(), out[-2000:]
    assert list(points.glob("density=*/summary.parquet")) == [], "the job kept a partial chunk"
    rerun = finish(start(tmp_path, "-j2"))
    assert "IncompleteFilesException" not in rerun
    assert "Nothing to be done" in finish(start(tmp_path, "-n", "--cores", "1"))
    summary = pd.read_parquet(points / "summary.parquet")
    assert sorted(summary["density"].unique()) == values and len(summary) == 16
