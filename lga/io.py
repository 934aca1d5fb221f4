"""Parquet and npz writing: atomic (temporary name, then rename), metadata on every file."""

from __future__ import annotations

import json
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

META_KEY = b"lga"


@contextmanager
def atomic_path(path: str | os.PathLike):
    """Yield a temporary path beside ``path``; rename it to ``path`` only on success."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def table(columns: dict[str, np.ndarray], meta: dict) -> pa.Table:
    """A pyarrow table from equal-length columns, with ``meta`` as JSON under key ``lga``."""
    tab = pa.table({k: pa.array(np.asarray(v)) for k, v in columns.items()})
    return tab.replace_schema_metadata({META_KEY: json.dumps(meta, sort_keys=True).encode()})


def write_parquet(columns: dict[str, np.ndarray], path, meta: dict) -> None:
    """Write columns as one Parquet file, atomically."""
    tab = table(columns, meta)
    with atomic_path(path) as tmp:
        pq.write_table(tab, tmp, compression="zstd")


def read_meta(path) -> dict:
    """The ``lga`` metadata of a Parquet file."""
    md = pq.read_schema(path).metadata or {}
    return json.loads(md[META_KEY])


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


def write_npz(path, **arrays) -> None:
    """Write a compressed ``.npz`` atomically (no pickled objects)."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, **arrays)


def read_npz(path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}
