"""A per-point or per-run file is read only for the point it stands for: its metadata (scene,
the parameters the point fixes, seeds, steps, master seed) are compared with the point's, and a
file taken from another point is refused in one line naming the file and the value
(``lga.sweeps.points.check_point_meta``, shared by every reader of the workflow's scripts)."""

import shutil
from pathlib import Path

import pytest

from lga.sweeps.points import PointFileError, check_point_meta, expected_meta, meta_mismatch

from .helpers import TINY_JAM
from .test_workflow import importable, make_workflow, snakemake

META = {"scene": "jam", "params": {"density": 0.3, "g": 0.2, "W": 20, "friction": True},
        "seeds": [0, 1], "steps": 300, "master_seed": 0}  # fmt: skip
EXPECT = {"scene": "jam", "fixed": {"g": "0.2", "W": "20", "friction": "true"},
          "points": {"density=0.3": {"density": "0.3"}, "density=0.1": {"density": "0.1"}},
          "seeds": 2, "steps": 300, "master_seed": 0}  # fmt: skip


def test_the_file_of_its_own_point_passes():
    check_point_meta("f", META, **expected_meta(EXPECT, "density=0.3"))
    # 0.30 and 0.3 are one value (canonical text), an int W and a float 20.0 too
    same = {**META, "params": {**META["params"], "W": 20.0}}
    check_point_meta("f", same, **expected_meta(EXPECT, "density=0.3"))


@pytest.mark.parametrize(
    "change, message",
    [
        ({}, "density is 0.3 in the file, 0.1 for this point"),  # another point's file
        ({"scene": "hopper"}, "scene is hopper in the file, jam for this point"),
        ({"seeds": [0, 1, 2]}, "seeds is 0-2 in the file, 0-1 for this point"),
        ({"steps": 600}, "steps is 600 in the file, 300 for this point"),
        ({"master_seed": 7}, "master_seed is 7 in the file, 0 for this point"),
    ],
)
def test_another_points_file_is_refused_naming_the_value(change, message):
    point = "density=0.1" if not change else "density=0.3"
    meta = {**META, **change}
    path = "results/sweeps/s/density=0.1/summary.parquet"
    with pytest.raises(PointFileError) as err:
        check_point_meta(path, meta, **expected_meta(EXPECT, point))
    text = str(err.value)
    assert text == f"{path}: {message}; delete it and rerun"
    assert "\n" not in text


def test_a_fixed_parameter_that_differs_is_named():
    meta = {**META, "params": {**META["params"], "g": 0.25}}
    found = meta_mismatch(meta, **expected_meta(EXPECT, "density=0.3"))
    assert found == ("g", "0.25", "0.2")


def test_a_file_without_metadata_is_refused():
    with pytest.raises(PointFileError, match="^f: has no run metadata"):
        check_point_meta("f", {}, **expected_meta(EXPECT, "density=0.3"))


@pytest.mark.skipif(not importable("snakemake"), reason="snakemake is not installed")
def test_a_summary_copied_from_another_point_stops_the_aggregate(tmp_path):
    """The issue's case: density=0.4's summary copied over density=0.1's in a sweep without
    manifests; the rerun's aggregate job refuses it, naming the file and the parameter, and
    leaves the tables as they were (before, the copy was aggregated and a row was lost)."""
    make_workflow(tmp_path, {"tiny": {**TINY_JAM, "outputs": ["summary"]}})
    first = snakemake(tmp_path, "-j1", "results/sweeps/tiny/stats.parquet")
    assert first.returncode == 0, first.stderr[-3000:]
    sweep = tmp_path / "results" / "sweeps" / "tiny"
    stats = (sweep / "stats.parquet").read_bytes()
    shutil.copy(
        sweep / "density=0.4" / "summary.parquet", sweep / "density=0.1" / "summary.parquet"
    )
    again = snakemake(tmp_path, "-j1", "results/sweeps/tiny/stats.parquet")
    assert again.returncode != 0, "the copied file was aggregated"
    log = (tmp_path / "results" / "logs" / "aggregate" / "tiny.log").read_text()
    want = (
        "results/sweeps/tiny/density=0.1/summary.parquet: density is 0.4 in the file, "
        "0.1 for this point; delete it and rerun"
    )
    assert want in log and want in again.stderr
    assert "Traceback" not in log
    assert not (sweep / "stats.parquet").exists() or (sweep / "stats.parquet").read_bytes() == stats


READERS = ["aggregate", "waves", "clog_times", "clog_avalanches", "clog_steady",
           "discharge_stats", "kinematic_table", "interplay_table", "interplay_rhoc"]  # fmt: skip


@pytest.mark.parametrize("script", READERS)
def test_every_reader_of_point_files_checks_them(script):
    """Each workflow script that reads per-point files checks them against the rule's param
    `expect` through the one shared function (workflow_io.check_points)."""
    root = Path(__file__).resolve().parents[1] / "workflow"
    text = (root / "scripts" / f"{script}.py").read_text()
    assert "check_points(" in text and "expect" in text
    rules = "".join(p.read_text() for p in (root / "rules").glob("*.smk"))
    assert f'"../scripts/{script}.py"' in rules
