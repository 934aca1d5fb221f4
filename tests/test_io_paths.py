"""Paths that are not plain files, a full disk, and tables whose files disagree on their columns
(docs/reliability.md): each is refused or named before it can mislead.
"""

import errno
import os
import socket

import numpy as np
import pyarrow.parquet as pq
import pytest

from lga import io
from lga.errors import ParameterError


def small(path, value=1.0, columns=("a", "b")):
    io.write_parquet({c: np.array([value, 2 * value]) for c in columns}, path, {"k": value})


# ------------------------------------------------------------------ paths that are not files
def test_a_fifo_is_refused_and_left_in_place(tmp_path):
    fifo = tmp_path / "out.parquet"
    os.mkfifo(fifo)
    with pytest.raises(ParameterError, match="summary=.*must be a file path, not a FIFO"):
        io.check_output_path(fifo, "summary")
    with pytest.raises(ParameterError, match="is a FIFO, not a file"):
        small(fifo)
    assert fifo.exists() and not fifo.is_file()  # the rename did not replace the node
    assert not list(tmp_path.glob(".*.part"))  # no temporary file left


def test_a_socket_is_refused(tmp_path):
    path = tmp_path / "s.parquet"
    with socket.socket(socket.AF_UNIX) as sock:
        sock.bind(str(path))
        with pytest.raises(ParameterError, match="not a socket"):
            io.check_output_path(path, "out")


def test_a_device_is_refused():
    with pytest.raises(
        ParameterError, match="summary='/dev/null': must be a file path, not a character device"
    ):
        io.check_output_path("/dev/null", "summary")
    # (atomic_path's own refusal is tested on a FIFO above: a regression here, run as root,
    # would replace the machine's /dev/null)


def test_a_symlink_is_written_through_and_kept(tmp_path):
    target = tmp_path / "data" / "real.parquet"
    target.parent.mkdir()
    small(target, 1.0)
    link = tmp_path / "link.parquet"
    link.symlink_to(target)
    assert io.check_output_path(link, "out") == target
    small(link, 5.0)
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert io.read_meta(target) == {"k": 5.0}
    assert not list(tmp_path.glob(".*.part")) and not list(target.parent.glob(".*.part"))


def test_a_symlink_to_a_fifo_is_refused(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    link = tmp_path / "link.parquet"
    link.symlink_to(fifo)
    with pytest.raises(ParameterError, match="FIFO"):
        io.check_output_path(link, "out")
    with pytest.raises(ParameterError, match="FIFO"):
        small(link)


# ------------------------------------------------------------------ a full disk
def test_a_full_disk_names_the_file_and_leaves_nothing(tmp_path, monkeypatch):
    """pyarrow's own message on ENOSPC names no file; atomic_path adds it. The final path stays
    as it was (here: absent) and the temporary file goes."""

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "Error writing bytes to file. Detail: [errno 28] No space")

    monkeypatch.setattr(pq, "write_table", full)
    path = tmp_path / "t.parquet"
    with pytest.raises(OSError, match=f"{path}: could not be written") as err:
        small(path)
    assert err.value.errno == errno.ENOSPC
    assert not path.exists() and not list(tmp_path.glob(".*"))


# ------------------------------------------------------------------ tables of many files
def test_a_file_with_a_column_missing_is_named(tmp_path):
    paths = [tmp_path / f"{i}.parquet" for i in range(3)]
    small(paths[0])
    small(paths[1], columns=("a",))
    small(paths[2])
    with pytest.raises(ValueError, match=f"{paths[1]}: has no column 'b' \\(unlike {paths[0]}\\)"):
        io.read_many(paths)
    small(paths[1], columns=("a", "b", "c"))
    with pytest.raises(ValueError, match="an extra column 'c'"):
        io.read_many(iter(paths))  # any iterable of paths
    small(paths[1])
    frame, metas, rows = io.read_many(paths)
    assert list(frame.columns) == ["a", "b"] and rows == [2, 2, 2] and len(metas) == 3


def test_lga_run_on_a_full_disk_leaves_no_output(tmp_path, monkeypatch, capsys):
    """The second of two outputs fails to write: exit 2, one line naming the file, and the
    first output (already renamed to its final path) is removed and named."""
    from lga import cli

    real = pq.write_table
    calls = []

    def full_on_second(table, where, **kwargs):
        calls.append(where)
        if len(calls) == 2:
            raise OSError(errno.ENOSPC, "Error writing bytes to file. Detail: [errno 28]")
        return real(table, where, **kwargs)

    monkeypatch.setattr(pq, "write_table", full_on_second)
    trace, summary = tmp_path / "t.parquet", tmp_path / "s.parquet"
    argv = ["run", "box", "--set", "H=30", "--set", "W=30", "--steps", "5", "--no-progress",
            "--out", str(trace), "--summary", str(summary)]  # fmt: skip
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "could not be written" in err[0] and "removed" in err[0], err
    assert len(calls) == 2
    assert not trace.exists() and not summary.exists() and not list(tmp_path.glob(".*"))


# ------------------------------------------------------------------ files without checksums
@pytest.mark.parametrize("kind", ["ints", "text", "empty"])
def test_a_file_without_page_checksums_is_refused(tmp_path, kind):
    """pyarrow verifies a page's CRC only where the page has one: a file written without them
    was read unchecked. Every reader refuses it, naming the file; the same table with checksums
    (lga's writer) reads back. An empty table has no page to check."""
    import pyarrow as pa

    data = {"ints": {"a": [1, 2, 3]}, "text": {"s": ["x", "y", "x"]}, "empty": {"a": []}}[kind]
    tab = pa.table(data) if kind != "empty" else pa.table({"a": pa.array([], pa.int64())})
    bare, good = tmp_path / "bare.parquet", tmp_path / "good.parquet"
    pq.write_table(tab, bare, write_page_checksum=False)
    io.write_parquet(tab, good, {"k": 1})
    assert io.read_frame(good).shape[0] == tab.num_rows
    if kind == "empty":
        assert io.read_frame(bare).shape[0] == 0
        return
    with pytest.raises(io.CorruptFileError, match=f"{bare}: .*without page checksums"):
        io.read_frame(bare)
    with pytest.raises(io.CorruptFileError, match="without page checksums"):
        io.read_many([good, bare])
