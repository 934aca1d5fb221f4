"""`lga batch`: several sweep points in one process give exactly the files `lga run`
gives for each point. (That chunks of a sweep in the workflow give the same files as one job per
point is tested in test_resume.py, next to the other workflow runs.)
"""

import json
import subprocess
import sys

import pytest

from lga import cli
from lga.sweeps import batch
from lga.sweeps.points import OUTPUT_FILES, expand_points

from .helpers import same_file
from .test_workflow import ROOT

FIXED = ["H=60", "W=20", "g=0.2", "p=0.1", "mu=0.02", "friction=true"]
AXES = {"density": ["0.1", "0.4"], "outlet_width": ["4", "6"]}
RUN = ["--seeds", "0-1", "--steps", "200", "--record-every", "5", "--quiet-steps", "50"]


def sets(items):
    return [arg for item in items for arg in ("--set", item)]


def batch_args(root, *extra, outputs="summary,trace,snapshots,entropy,spacetime"):
    return ["jam", *sets(FIXED), "--axes", json.dumps(AXES), "--outputs", outputs,
            "--every", "50", *RUN, "--root", str(root), *extra]  # fmt: skip


def test_batch_files_equal_lga_run(tmp_path):
    root = tmp_path / "batch"
    assert batch.main(batch_args(root, "--log-dir", str(tmp_path / "logs"))) == 0
    points = expand_points(AXES)
    assert sorted(p.name for p in root.iterdir()) == sorted(points)
    for name, values in points.items():
        ref = tmp_path / "ref" / name
        flags = {"trace": "--out", "summary": "--summary", "snapshots": "--snapshots",
                 "entropy": "--entropy", "spacetime": "--spacetime"}  # fmt: skip
        files = [arg for kind, flag in flags.items() for arg in (flag, ref / OUTPUT_FILES[kind])]
        point_sets = sets([*FIXED, *(f"{k}={v}" for k, v in values.items())])
        cmd = ["run", "jam", *point_sets, *RUN, "--every", "50", "--no-progress"]
        assert cli.main([*cmd, *map(str, files)]) == 0
        for kind in flags:
            same_file(ref / OUTPUT_FILES[kind], root / name / OUTPUT_FILES[kind])
        log = (tmp_path / "logs" / f"{name}.log").read_text()
        assert "jam seed 0:" in log and "jam seed 1:" in log
    assert not list(root.rglob("*.part"))  # no temporary file left


def test_slice_and_skip_complete(tmp_path, capsys):
    root = tmp_path / "out"
    assert batch.main(batch_args(root, "--slice", "1:3", outputs="summary")) == 0
    names = list(expand_points(AXES))
    assert sorted(p.name for p in root.iterdir()) == sorted(names[1:3])
    before = (root / names[1] / "summary.parquet").stat().st_mtime_ns
    capsys.readouterr()
    assert batch.main(batch_args(root, "--skip-complete", outputs="summary")) == 0
    assert "2 points run, 2 skipped" in capsys.readouterr().err
    assert (root / names[1] / "summary.parquet").stat().st_mtime_ns == before
    assert sorted(p.name for p in root.iterdir()) == sorted(names)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--slice", "3:9"], "slice"),
        (["--slice", "x"], "START:STOP"),
        (["--set", "landing=1.5"], "landing="),
        (["--set", "g=1.5"], "--set g: given twice ('0.2' and '1.5')"),  # g is in FIXED
        (["--axes", "[1]"], "axes"),
        (["--axes", '{"g": ["0.1"]}'], "--set g: also an axis in --axes; give it once"),
        (["--outputs", "summary,movie"], "outputs"),
        (["--seeds", "3-1"], "seeds"),
    ],
)
def test_bad_input_exits_2(tmp_path, capsys, extra, message):
    args = batch_args(tmp_path / "out", outputs="summary")
    if extra[0] == "--outputs":
        args = [a for a in args if a != "summary"]
        args.remove("--outputs")
    assert batch.main([*args, *extra]) == 2
    err = capsys.readouterr().err
    assert err.startswith("lga batch: error:") and message in err
    assert not (tmp_path / "out").exists() or extra[0] == "--set"


def test_a_repeated_axis_value_exits_2_in_one_line(tmp_path, capsys):
    args = batch_args(tmp_path / "out", outputs="summary")
    at = args.index("--axes")
    args[at + 1] = '{"density": ["0.1", "0.1"]}'
    assert batch.main(args) == 2
    err = capsys.readouterr().err
    assert err.strip() == (
        "lga batch: error: axes: two axis values give the same point 'density=0.1'; "
        "list each value of an axis once"
    )
    assert not (tmp_path / "out").exists()


def test_module_runs_as_a_program(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "lga", "batch", *batch_args(tmp_path, "--slice", "0:1", outputs="summary")],
        capture_output=True, text=True, cwd=ROOT,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "density=0.1_outlet_width=4" / "summary.parquet").exists()
