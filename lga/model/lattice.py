"""Hexagonal lattice geometry: directions, neighbours and the one-byte cell format.

The lattice has ``H`` rows and ``W`` columns; row 0 is the top, gravity points to larger rows.
Columns are vertical lines of cells; odd columns sit half a cell lower than even ones, so every
cell has six neighbours: straight up and down in its own column and four diagonal ones at
+-30 degrees in the columns beside it.

Direction numbers follow the paper's Fig. 1: 0 = at rest, 1 = up, 2 = up-right, 3 = down-right,
4 = down, 5 = down-left, 6 = up-left. The opposite of ``i`` is ``opposite(i)``.

Cell byte: bit ``d`` (0..6) set = channel ``d`` holds a particle; bit 7 set = solid.
"""

from __future__ import annotations

import math

import numpy as np

MOVING = (1, 2, 3, 4, 5, 6)
CHANNELS = (0, 1, 2, 3, 4, 5, 6)
SOLID_BIT = 7
CHANNEL_MASK = 0x7F

#: angle of each moving direction in degrees, counter-clockwise from the +x axis
ANGLE = {1: 90.0, 2: 30.0, 3: -30.0, 4: -90.0, 5: -150.0, 6: 150.0}

#: unit vector (x right, y up) of each direction; index 0 is the rest channel (zero vector)
E = np.zeros((7, 2))
for _d, _a in ANGLE.items():
    E[_d] = (math.cos(math.radians(_a)), math.sin(math.radians(_a)))


def opposite(i: int) -> int:
    """Opposite moving direction: 1<->4, 2<->5, 3<->6."""
    return (i + 2) % 6 + 1


def rotate(i: int, k: int) -> int:
    """Moving direction ``i`` turned by ``k`` steps of 60 degrees clockwise (1 -> 2 -> ... -> 6)."""
    return (i - 1 + k) % 6 + 1


def neighbour_offset(d: int, column: int) -> tuple[int, int]:
    """Row and column offset of the neighbour in direction ``d`` of a cell in ``column``.

    Rows grow downwards. Odd columns sit half a cell lower, so the diagonal neighbours of an even
    column are one row higher than those of an odd column.
    """
    even = column % 2 == 0
    if d == 1:
        return (-1, 0)
    if d == 4:
        return (1, 0)
    if d == 2:
        return (-1, 1) if even else (0, 1)
    if d == 3:
        return (0, 1) if even else (1, 1)
    if d == 5:
        return (0, -1) if even else (1, -1)
    if d == 6:
        return (-1, -1) if even else (0, -1)
    raise ValueError(f"direction must be 1..6, got {d}")


def neighbour(
    r: int, c: int, d: int, H: int, W: int, periodic_y: bool = False, periodic_x: bool = False
) -> tuple[int, int] | None:
    """Cell reached from ``(r, c)`` in direction ``d``; ``None`` if it lies off the grid."""
    dr, dc = neighbour_offset(d, c)
    rr, cc = r + dr, c + dc
    if periodic_y:
        rr %= H
    if periodic_x:
        cc %= W
    if 0 <= rr < H and 0 <= cc < W:
        return rr, cc
    return None


def neighbour_grid(
    H: int, W: int, d: int, periodic_y: bool = False, periodic_x: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vectorised :func:`neighbour` for every cell: row, column (H, W) int arrays and a bool
    array that is False where the neighbour lies off the grid (row/column then clipped)."""
    r = np.arange(H)[:, None]
    c = np.arange(W)[None, :]
    dr = np.empty(W, dtype=np.int64)
    dc = np.empty(W, dtype=np.int64)
    for parity in (0, 1):
        dr[parity::2], dc[parity::2] = neighbour_offset(d, parity)
    rr = np.broadcast_to(r + dr[None, :], (H, W)).copy()
    cc = np.broadcast_to(c + dc[None, :], (H, W)).copy()
    if periodic_y:
        rr %= H
    if periodic_x:
        cc %= W
    inside = (rr >= 0) & (rr < H) & (cc >= 0) & (cc < W)
    return np.clip(rr, 0, H - 1), np.clip(cc, 0, W - 1), inside


def cell_centre(r: int, c: int) -> tuple[float, float]:
    """Centre of cell ``(r, c)`` in units of the cell spacing (x right, y up)."""
    return (c * math.sqrt(3) / 2, -(r + 0.5 * (c % 2)))


#: particles in a cell's byte (channels 0..6; bit 7, solid, is not a particle), by its value
PARTICLES = np.array([bin(v & CHANNEL_MASK).count("1") for v in range(256)], dtype=np.uint8)


def occupancy(cells: np.ndarray) -> np.ndarray:
    """Number of particles in each cell of a byte grid (uint8 array of any shape)."""
    return PARTICLES[cells].astype(np.int64)
