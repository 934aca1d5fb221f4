"""lga.io: the atomic writers leave no file behind when a write fails; one reader per kind."""

import importlib
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from lga import io
from lga.errors import ParameterError


def files(folder):
    return sorted(p.name for p in folder.rglob("*"))


def half_written(exc):
    """A stand-in writer that writes part of a file and then fails with ``exc``."""

    def write(_data, where, **_kwargs):
        with open(where, "wb") as fh:
            fh.write(b"PAR1 half a file")
        raise exc

    return write


@pytest.mark.parametrize("exc", [OSError("No space left on device"), KeyboardInterrupt()])
def test_failed_parquet_write_leaves_no_file(tmp_path, monkeypatch, exc):
    monkeypatch.setattr(io.pq, "write_table", half_written(exc))
    with pytest.raises(type(exc)):
        io.write_parquet({"a": np.arange(3)}, tmp_path / "t.parquet", {"scene": "box"})
    assert files(tmp_path) == []  # neither the final name nor the temporary one


def test_failed_write_keeps_the_previous_file(tmp_path, monkeypatch):
    path = tmp_path / "t.parquet"
    io.write_parquet({"a": np.arange(3)}, path, {"run": 1})
    monkeypatch.setattr(io.pq, "write_table", half_written(OSError("disk full")))
    with pytest.raises(OSError):
        io.write_parquet({"a": np.arange(5)}, path, {"run": 2})
    assert files(tmp_path) == ["t.parquet"]
    assert io.read_meta(path) == {"run": 1} and pq.read_table(path).num_rows == 3


def test_failed_npz_write_leaves_no_file(tmp_path, monkeypatch):
    def fail(fh, **arrays):
        fh.write(b"PK half a zip")
        raise OSError("disk full")

    monkeypatch.setattr(io.np, "savez_compressed", fail)
    with pytest.raises(OSError):
        io.write_npz(tmp_path / "deep" / "s.npz", cells=np.zeros(3))
    assert files(tmp_path) == ["deep"]


def test_atomic_path_renames_only_on_success(tmp_path):
    path = tmp_path / "x.txt"
    with io.atomic_path(path) as tmp:
        assert tmp.parent == tmp_path and tmp != path
        tmp.write_text("done")
        assert not path.exists()
    assert path.read_text() == "done" and files(tmp_path) == ["x.txt"]


def test_successful_write_removes_the_leftovers_of_a_killed_one(tmp_path):
    """A writer killed outright leaves its hidden temporary file; the next successful write of
    the same path removes it, and leaves another file's temporary alone."""
    path = tmp_path / "x.npz"
    (tmp_path / ".x.npz.abc12_45.part").write_bytes(b"half")  # as a SIGKILL leaves it
    (tmp_path / ".y.npz.def45678.part").write_bytes(b"other")
    (tmp_path / ".x.npzz.ghi78901.part").write_bytes(b"other name")
    (tmp_path / ".x.npz.old.jkl01234.part").write_bytes(b"x.npz.old's")
    with io.atomic_path(path) as tmp:
        tmp.write_text("done")
    assert files(tmp_path) == [
        ".x.npz.old.jkl01234.part",
        ".x.npzz.ghi78901.part",
        ".y.npz.def45678.part",
        "x.npz",
    ]


def test_parquet_round_trip_columns_and_frames(tmp_path):
    cols = {"seed": np.array([0, 1], np.int64), "flow": np.array([0.5, 0.25])}
    io.write_parquet(cols, tmp_path / "c.parquet", {"scene": "jam", "seeds": [0, 1]})
    assert io.read_meta(tmp_path / "c.parquet") == {"scene": "jam", "seeds": [0, 1]}
    assert io.read_meta(tmp_path / "c.parquet", io.SWEEP_KEY) == {}  # absent key
    frame = pd.DataFrame(cols, index=[5, 6])
    io.write_table(frame, tmp_path / "f.parquet", {"sweep": "s", "by": ["density"]})
    assert io.read_meta(tmp_path / "f.parquet", io.SWEEP_KEY) == {"sweep": "s", "by": ["density"]}
    assert io.read_meta(tmp_path / "f.parquet", "lga_sweep")["sweep"] == "s"
    assert io.read_meta(tmp_path / "f.parquet") == {}
    back = pd.read_parquet(tmp_path / "f.parquet")
    assert list(back.columns) == ["seed", "flow"]  # the index is not stored
    pd.testing.assert_frame_equal(back, frame.reset_index(drop=True))


def test_workflow_scripts_share_the_reader_and_writer(monkeypatch):
    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parents[1] / "workflow" / "scripts"))
    workflow_io = importlib.import_module("workflow_io")
    assert workflow_io.read_meta is io.read_meta and workflow_io.write_table is io.write_table


def test_snapshot_reader(tmp_path):
    meta = {"scene": "pipe", "seeds": [2]}
    io.write_npz(
        tmp_path / "s.npz",
        cells=np.ones((1, 2, 3, 4), np.uint8),
        locked=np.zeros((1, 2, 3, 4), bool),
        steps=np.array([0, 5]),
        seeds=np.array([2]),
        meta=json.dumps(meta),
    )
    snaps = io.read_snapshots(tmp_path / "s.npz")
    assert snaps["meta"] == meta and snaps["cells"].shape == (1, 2, 3, 4)
    assert list(snaps["steps"]) == [0, 5] and list(snaps["seeds"]) == [2]
    assert str(io.read_npz(tmp_path / "s.npz")["meta"]) == json.dumps(meta)


def test_snapshot_reader_refuses_other_files(tmp_path):
    (tmp_path / "text.npz").write_text("not a zip")
    io.write_npz(tmp_path / "other.npz", x=np.zeros(2))
    with pytest.raises(ParameterError, match="must be a snapshot file"):
        io.read_snapshots(tmp_path / "text.npz")
    with pytest.raises(ParameterError, match="no array 'cells'"):
        io.read_snapshots(tmp_path / "other.npz")
    with pytest.raises(ParameterError, match="snapshots=.*must be an existing file"):
        io.read_snapshots(tmp_path / "none.npz")


def test_output_path_check_creates_nothing(tmp_path):
    (tmp_path / "file").write_text("x")
    assert io.check_output_path(tmp_path / "a" / "b" / "t.parquet", "out").name == "t.parquet"
    assert io.check_output_path(tmp_path / "file", "out")  # an existing file is replaced
    for bad, message in [(tmp_path, "not a folder"), (tmp_path / "file" / "t", "in a folder")]:
        with pytest.raises(ParameterError, match=f"out=.*{message}"):
            io.check_output_path(bad, "out")
    assert files(tmp_path) == ["file"]


def test_read_many_equals_one_file_at_a_time(tmp_path):
    """read_many gives the frame that concatenating pandas.read_parquet of each file gives,
    each file's metadata and row count; files of different lengths, a column of strings."""
    rng = np.random.default_rng(3)
    paths = []
    for i, n in enumerate([3, 1, 4, 2]):
        path = tmp_path / f"p{i}" / "summary.parquet"
        path.parent.mkdir()
        columns = {"scene": np.array(["jam"] * n, dtype=object), "seed": np.arange(n) + 10 * i,
                   "flow_rate": rng.random(n), "jammed": rng.random(n) < 0.5}  # fmt: skip
        io.write_parquet(columns, path, {"point": i, "params": {"density": 0.1 * i}})
        paths.append(path)
    frame, metas, rows = io.read_many(paths)
    expected = pd.concat([pd.read_parquet(p) for p in paths], ignore_index=True)
    assert frame.equals(expected) and list(frame.dtypes) == list(expected.dtypes)
    assert metas == [io.read_meta(p) for p in paths] and metas[2]["point"] == 2
    assert rows == [3, 1, 4, 2]
    with pytest.raises(ValueError, match="no files"):
        io.read_many([])
