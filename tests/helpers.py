"""Small scenes and decision arrays shared by the engine tests."""

from __future__ import annotations

import signal

import numpy as np
import pyarrow.parquet as pq

from lga.engine import kernels
from lga.engine.simulate import pack_plane, words_per_column
from lga.model.geometry import Geometry

from . import reference


def default_sigint() -> None:
    """``preexec_fn`` of a child that a test interrupts with SIGINT: a suite started in the
    background of a non-interactive shell inherits SIGINT ignored, and so would the child
    (Python keeps an ignored SIGINT ignored), so the signal would never arrive."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def walled_geometry(
    H,
    W,
    outlet=(),
    region_rows=None,
    periodic_y=False,
    periodic_x=False,
    walls=True,
    extra_solid=(),
):
    """A box with walls on all sides (unless periodic), optional bottom outlet columns."""
    solid = np.zeros((H, W), bool)
    if walls:
        if not periodic_y:
            solid[0] = solid[-1] = True
        if not periodic_x:
            solid[:, 0] = solid[:, -1] = True
    for c in outlet:
        solid[-1, c] = False
    for r, c in extra_solid:
        solid[r, c] = True
    region = np.zeros((H, W), bool)
    if region_rows is not None:
        region[region_rows[0] : region_rows[1]] = True
    region &= ~solid
    return Geometry(
        solid=solid,
        fill=~solid,
        friction_region=region,
        periodic_y=periodic_y,
        periodic_x=periodic_x,
    )


def random_cells(rng, geometry, n, density=0.4):
    """n random byte grids with each channel occupied with probability ``density``."""
    H, W = geometry.shape
    cells = np.zeros((n, H, W), np.uint8)
    for d in range(7):
        cells |= (rng.random((n, H, W)) < density).astype(np.uint8) << d
    cells[:, geometry.solid] = 0
    return cells


def random_decisions(rng, steps, geometry, g=0.3, p=0.3, mu=0.3, roughness=0.5, landing=0.0):
    """Per-step decision dicts for the reference and the same decisions packed for the kernel."""
    H, W = geometry.shape
    per_step = [
        reference.decisions_from_rng(rng, (H, W), g, p, mu, roughness, landing)
        for _ in range(steps)
    ]
    packed = np.zeros((steps, kernels.N_KINDS, W, words_per_column(H)), np.uint64)
    for s, dec in enumerate(per_step):
        for name, kind in reference.KINDS.items():
            packed[s, kind] = pack_plane(dec[name])
    return per_step, packed


#: a two-point jam sweep small enough for the workflow tests (a sweep file's mapping)
TINY_JAM = {
    "scene": "jam",
    "steps": 300,
    "seeds": 2,
    "set": {"g": 0.2, "p": 0.1, "mu": 0.02, "friction": True, "H": 60, "W": 20},
    "axes": {"density": [0.1, 0.4]},
    "outputs": ["summary", "snapshots"],
    "snapshot_every": 100,
}


def same_file(a, b):
    """Two output files (Parquet with its metadata, or .npz) hold the same content."""
    if a.suffix == ".parquet":
        ta, tb = pq.read_table(a), pq.read_table(b)
        assert ta.equals(tb), a
        assert ta.schema.metadata == tb.schema.metadata, a
    else:
        da, db = np.load(a), np.load(b)
        assert sorted(da.files) == sorted(db.files)
        for key in da.files:
            assert np.array_equal(da[key], db[key]), (a, key)
