"""Reading and writing the package's files: one writer and one reader per kind of file.

* :func:`write_parquet` writes a table (columns, a data frame or a pyarrow table) with JSON
  metadata under a schema key; :func:`write_npz` writes arrays. Both are atomic: the file is
  written under a temporary name in the target folder and renamed when complete
  (:func:`atomic_path`), so a half-written file never appears at the final path.
* :func:`read_meta` reads the JSON metadata of a Parquet file (key ``lga``, or the workflow's
  ``lga_sweep``); :func:`read_frame` (:func:`read_arrow`, :func:`read_many`) its rows;
  :func:`read_npz` the arrays of an ``.npz``, :func:`read_snapshots` a snapshot file with its
  parsed metadata. Parquet files are written with page checksums and read with them verified:
  a truncated or damaged file, or one written without checksums, raises
  :class:`CorruptFileError` naming it.
* :func:`check_output_path` checks, before any work, that a file can be written at a path.

The workflow scripts use these too (``workflow/scripts``).
"""

from __future__ import annotations

import glob
import json
import os
import secrets
import stat
import zipfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from lga.errors import ParameterError

#: schema key of a run's metadata (``lga run`` files)
META_KEY = b"lga"
#: schema key of a sweep table's metadata (the workflow's aggregate tables)
SWEEP_KEY = b"lga_sweep"
#: arrays of a snapshot file (``lga run --snapshots``)
SNAPSHOT_ARRAYS = ("cells", "locked", "steps", "seeds", "meta")


def _bad(message: str) -> Exception:
    """A :class:`lga.errors.ParameterError`: a bad path names the option and what is allowed."""
    return ParameterError(message)


def _key(key: bytes | str) -> bytes:
    return key.encode() if isinstance(key, str) else key


#: longest file name (bytes) of the file systems the package writes to (Linux, macOS)
NAME_MAX = 255
#: a temporary name is ``.`` + a prefix of the final name + ``.`` + 8 random characters +
#: ``.part``; the prefix is cut so that the temporary name is never longer than the final one
#: may be (:data:`NAME_MAX`)
_TMP_EXTRA = len("..") + 8 + len(".part")


def _tmp_prefix(name: str) -> str:
    """``.`` + the start of ``name`` that leaves room for the rest of a temporary name."""
    room = NAME_MAX - _TMP_EXTRA
    cut = name.encode()[:room].decode(errors="ignore")
    return f".{cut}."


#: final paths this process has written (through :func:`atomic_path`), for :func:`remove_written`
_WRITTEN: list[Path] = []


def written() -> int:
    """How many files this process has written through :func:`atomic_path` so far."""
    return len(_WRITTEN)


def remove_written(since: int = 0) -> list[Path]:
    """Delete the files this process has written through :func:`atomic_path` after the first
    ``since`` of them (see :func:`written`), and return them.

    Called when a job is interrupted (Ctrl-C): a job whose outputs are only partly there
    would otherwise leave Snakemake an incomplete job to refuse on the next run.
    """
    removed = []
    while len(_WRITTEN) > since:
        path = _WRITTEN.pop()
        if path.exists():
            path.unlink()
            removed.append(path)
    return removed


@contextmanager
def atomic_path(path: str | os.PathLike):
    """Yield a temporary path beside ``path``; rename it to ``path`` only on success.

    The folder is created if missing. The temporary file is created with the mode a plain
    ``open(path, "w")`` would give (0666 less the umask, so group members can read results on
    a shared file system), and its name fits wherever ``path``'s does. On any exception (or
    interrupt) the temporary file is removed and ``path`` is left as it was: absent, or the
    previous complete file. A process killed outright (no clean-up) leaves its hidden
    ``.NAME.XXXXXXXX.part``; the next successful write of ``path`` removes such leftovers (one
    writer per path, as in the workflow).
    """
    path = _final_path(Path(path))
    path.parent.mkdir(parents=True, exist_ok=True)
    prefix = _tmp_prefix(path.name)
    while True:
        tmp = path.parent / f"{prefix}{secrets.token_hex(4)}.part"
        try:
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
            break
        except FileExistsError:
            continue
    try:
        try:
            yield tmp
            os.replace(tmp, path)
        except OSError as err:  # a full disk, a quota: name the file (writers often do not)
            if os.fspath(path) in str(err):
                raise
            detail = " ".join(str(err).split()) or type(err).__name__
            raise OSError(err.errno, f"{os.fspath(path)}: could not be written ({detail})") from err
        _WRITTEN.append(path)
        # the leftovers: the prefix, 8 random characters, the suffix
        for stale in path.parent.glob(f"{glob.escape(prefix)}{'?' * 8}.part"):
            stale.unlink(missing_ok=True)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _kind(path: Path) -> str | None:
    """What ``path`` is if it exists and is neither a regular file nor a folder (``None``
    otherwise): a FIFO, a socket, a device."""
    try:
        mode = path.stat().st_mode
    except (FileNotFoundError, NotADirectoryError):
        return None
    for test, name in (
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISSOCK, "a socket"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
    ):
        if test(mode):
            return name
    return None


def _final_path(path: Path) -> Path:
    """Where a file written at ``path`` lands: through a symbolic link to the file it names
    (the link is kept), never over a FIFO, socket or device (the rename would replace the node:
    refused, like a folder)."""
    if path.is_symlink():
        path = Path(os.path.realpath(path))
    kind = _kind(path)
    if kind is not None:
        raise _bad(f"{os.fspath(path)!r}: is {kind}, not a file; choose a file path")
    return path


def check_output_path(path: str | os.PathLike, option: str) -> Path:
    """Raise :class:`lga.errors.ParameterError` naming ``option`` unless a file can be written at ``path``.

    Nothing is created: the path must not be a folder, a FIFO, a socket or a device, and its
    nearest existing parent must be a folder this process may write into (missing folders below
    it are created when writing). A symbolic link is written through: the file it names is
    replaced, the link stays.
    """
    text = os.fspath(path)
    if not text or text.endswith(("/", os.sep)):
        raise _bad(f"{option}={text!r}: must be a file path, not a folder")
    path = Path(text)
    for part in path.parts:
        if len(os.fsencode(part)) > NAME_MAX:
            raise _bad(
                f"{option}={text[:40]!r}...: each file or folder name must have at most "
                f"{NAME_MAX} bytes ({len(os.fsencode(part))} given)"
            )
    if path.is_dir():
        raise _bad(f"{option}={text!r}: must be a file path, not a folder")
    kind = _kind(path)
    if kind is not None:
        raise _bad(f"{option}={text!r}: must be a file path, not {kind}")
    if path.is_symlink():
        path = Path(os.path.realpath(path))  # written through the link, which stays
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise _bad(f"{option}={text!r}: must be in a folder, but {str(parent)!r} is a file")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise _bad(f"{option}={text!r}: must be in a writable folder ({str(parent)!r} is not)")
    return path


# ----------------------------------------------------------------------------- Parquet
def table(data, meta: dict, key: bytes | str = META_KEY) -> pa.Table:
    """A pyarrow table with ``meta`` as JSON under schema key ``key``.

    ``data`` is a mapping of equal-length columns, a pandas data frame (its index is dropped)
    or a pyarrow table.
    """
    if isinstance(data, pa.Table):
        tab = data
    elif hasattr(data, "columns") and hasattr(data, "iloc"):  # a pandas DataFrame
        tab = pa.Table.from_pandas(data, preserve_index=False)
    else:
        tab = pa.table({k: pa.array(np.asarray(v)) for k, v in data.items()})
    metadata = {**(tab.schema.metadata or {}), _key(key): json.dumps(meta, sort_keys=True).encode()}
    return tab.replace_schema_metadata(metadata)


def write_parquet(data, path, meta: dict, key: bytes | str = META_KEY) -> None:
    """Write ``data`` (see :func:`table`) as one Parquet file, atomically, with ``meta``."""
    tab = table(data, meta, key)
    with atomic_path(path) as tmp:
        # page checksums (CRC-32 of every page), verified by the readers below
        pq.write_table(tab, tmp, compression="zstd", write_page_checksum=True)


def write_table(frame, path, meta: dict, key: bytes | str = SWEEP_KEY) -> None:
    """A workflow table: :func:`write_parquet` with the metadata under ``lga_sweep``."""
    write_parquet(frame, path, meta, key)


def _meta_of(schema: pa.Schema, key: bytes | str) -> dict:
    raw = (schema.metadata or {}).get(_key(key))
    return json.loads(raw) if raw else {}


class CorruptFileError(ValueError):
    """A result file exists but cannot be read back as written (truncated, damaged, or a
    page whose checksum does not match); the message names the file and how to recover."""

    def __init__(self, path, reason):
        reason = " ".join(str(reason).split())
        super().__init__(
            f"{os.fspath(path)}: damaged Parquet file ({reason}); delete it and run the "
            "workflow again (the job that wrote it reruns), or rerun the lga command that "
            "wrote it"
        )


def _has_page_checksum(path, metadata: pq.FileMetaData) -> bool:
    """Whether the first page of ``path`` carries a CRC (field 4 of its Thrift page header).

    pyarrow verifies a page's checksum when it has one and reads a page without one silently, so
    a file written without checksums (by another writer, or a copy made elsewhere) would pass
    unchecked. The page header is Thrift's compact protocol: fields 1-3 (type, sizes) are i32,
    each a one-byte field header and a varint; a ``crc`` follows as field 4 when present. A file
    without rows has nothing to check.
    """
    if metadata.num_rows == 0 or metadata.num_row_groups == 0 or metadata.num_columns == 0:
        return True
    column = metadata.row_group(0).column(0)
    offset = column.dictionary_page_offset if column.has_dictionary_page else None
    offset = column.data_page_offset if offset is None else offset
    with open(path, "rb") as fh:
        fh.seek(offset)
        head = fh.read(64)
    pos, field = 0, 0
    while pos < len(head):
        byte = head[pos]
        pos += 1
        if byte == 0 or byte & 0x0F != 5:  # stop, or a field that is not an i32: past the CRC
            return False
        field += byte >> 4
        if byte >> 4 == 0 or field > 4:  # a long-form field id: not one of fields 1-4
            return False
        if field == 4:
            return True
        while pos < len(head) and head[pos] & 0x80:  # the field's varint
            pos += 1
        pos += 1
    return False


@contextmanager
def _reading(path):
    """Turn a Parquet reader's error about ``path``'s content into :class:`CorruptFileError`
    (a missing file stays a FileNotFoundError)."""
    try:
        yield
    except FileNotFoundError:
        raise
    except (pa.ArrowException, OSError) as err:
        raise CorruptFileError(path, err) from None


def _require_checksums(path, metadata: pq.FileMetaData) -> None:
    if not _has_page_checksum(path, metadata):
        reason = "written without page checksums, so its pages cannot be verified"
        raise CorruptFileError(path, reason)


def read_meta(path, key: bytes | str = META_KEY) -> dict:
    """The JSON metadata stored under ``key`` in a Parquet file's schema ({} if absent)."""
    with _reading(path):
        return _meta_of(pq.read_schema(path), key)


def read_arrow(path, columns=None, filters=None) -> pa.Table:
    """A Parquet file as a pyarrow table, every page checksum verified; raises
    :class:`CorruptFileError` naming the file if it is truncated or damaged."""
    with _reading(path):
        pf = pq.ParquetFile(path, page_checksum_verification=True)
        _require_checksums(path, pf.metadata)
        if filters is None:  # the file opened once: its footer is read for the check already
            return pf.read(columns=columns)
        return pq.read_table(
            path, columns=columns, filters=filters, page_checksum_verification=True
        )


def read_frame(path, columns=None, filters=None):
    """A Parquet file as a pandas data frame (as ``pandas.read_parquet`` gives it), every page
    checksum verified (:func:`read_arrow`)."""
    return read_arrow(path, columns=columns, filters=filters).to_pandas()


def read_many(paths, key: bytes | str = META_KEY):
    """Many small Parquet files of one schema (written by :func:`write_parquet` from columns,
    so with no pandas index) as one data frame, and each file's metadata.

    Returns ``(frame, metas, rows)``: the rows of every file in order (a fresh index), as
    ``pandas.concat([pandas.read_parquet(p) for p in paths], ignore_index=True)`` gives them,
    the list of :func:`read_meta` of each file and the number of rows of each file. Each file
    is opened once and the tables are joined before the one conversion to pandas, which
    is what keeps a sweep of many thousand summaries quick to aggregate
    (docs/performance.md).
    """
    tables = []
    metas = []
    first = None
    for path in paths:
        with _reading(path):
            pf = pq.ParquetFile(path, page_checksum_verification=True)
            _require_checksums(path, pf.metadata)
            tab = pf.read()
        first = path if first is None else first
        if tables and tab.schema.names != tables[0].schema.names:
            want, names = tables[0].schema.names, tab.schema.names
            missing = [c for c in want if c not in names]
            extra = [c for c in names if c not in want]
            what = f"no column {missing[0]!r}" if missing else f"an extra column {extra[0]!r}"
            if not missing and not extra:
                what = "its columns in another order"
            raise ValueError(
                f"{os.fspath(path)}: has {what} (unlike {os.fspath(first)}); the files of "
                "one table must have the same columns: delete it and rerun the job that wrote it"
            )
        metas.append(_meta_of(tab.schema, key))
        tables.append(tab.replace_schema_metadata(None))
    if not tables:
        raise ValueError("read_many: no files")
    frame = pa.concat_tables(tables, promote_options="default").to_pandas()
    return frame, metas, [tab.num_rows for tab in tables]


def with_params(columns: dict[str, np.ndarray], scene: str, params: dict) -> dict:
    """Summary columns plus the scene name and every resolved parameter, one value per row."""
    n = len(next(iter(columns.values())))
    out = {"scene": np.array([scene] * n, dtype=object)}
    out.update(columns)
    for key, value in sorted(params.items()):
        if key in out:
            continue
        if isinstance(value, bool):
            out[key] = np.full(n, value, dtype=bool)
        elif isinstance(value, int):
            out[key] = np.full(n, value, dtype=np.int64)
        elif isinstance(value, float):
            out[key] = np.full(n, value, dtype=np.float64)
        else:
            out[key] = np.array([str(value)] * n, dtype=object)
    return out


# ----------------------------------------------------------------------------- npz
def write_npz(path, **arrays) -> None:
    """Write a compressed ``.npz`` atomically (no pickled objects)."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, **arrays)


def read_npz(path) -> dict[str, np.ndarray]:
    """Every array of an ``.npz`` file (pickled objects are refused)."""
    with np.load(path, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


def read_snapshots(path, option: str = "snapshots") -> dict:
    """A snapshot file of ``lga run --snapshots``: its arrays, ``meta`` parsed from JSON.

    Raises :class:`lga.errors.ParameterError` naming ``option`` if the file is missing or is not a
    snapshot file.
    """
    try:
        data = read_npz(path)
    except FileNotFoundError:
        raise _bad(f"{option}={os.fspath(path)!r}: must be an existing file") from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError):
        raise _bad(
            f"{option}={os.fspath(path)!r}: must be a snapshot file of lga run --snapshots "
            "(an .npz)"
        ) from None
    missing = [name for name in SNAPSHOT_ARRAYS if name not in data]
    if missing:
        raise _bad(
            f"{option}={os.fspath(path)!r}: must be a snapshot file of lga run --snapshots "
            f"(no array {missing[0]!r})"
        )
    data["meta"] = json.loads(str(data["meta"]))
    return data


def write_result(res, paths: dict) -> None:
    """Write the outputs of a :class:`lga.sim.Result`, each kind to its path, atomically.

    ``paths`` maps output kinds (``trace``, ``summary``, ``snapshots``, ``entropy``,
    ``spacetime``, ``avalanches``: lga.sweeps.points.OUTPUT_FILES) to paths; the one writer that
    ``lga run`` and ``lga batch`` share.
    """
    meta = res.meta
    writers = {
        "trace": lambda p: write_parquet(res.trace(), p, meta),
        "summary": lambda p: write_parquet(
            with_params(res.summary(), res.scene, res.params), p, meta
        ),
        "entropy": lambda p: write_parquet(res.entropy(), p, meta),
        "spacetime": lambda p: write_parquet(res.spacetime(), p, meta),
        "avalanches": lambda p: write_parquet(res.avalanches(), p, meta),
        "snapshots": lambda p: write_npz(
            p,
            cells=res.output.snaps,
            locked=res.output.snap_locked,
            steps=res.output.snap_steps,
            seeds=res.seeds,
            meta=json.dumps(meta, sort_keys=True),
        ),
    }
    for kind, path in paths.items():
        writers[kind](path)
