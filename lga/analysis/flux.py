"""Particle flux through row boundaries, exact, from the byte grids of ``lga run --snapshots``.

A particle in moving channel ``d`` of cell ``x`` right after a step either streamed into ``x``
from its source cell (the neighbour in direction ``d + 3``) in that step or was reflected in
``x``; so the crossings of every row boundary are known exactly from one grid. These are
lattice observables: they use only :mod:`lga.model.lattice`.
"""

from __future__ import annotations

import numpy as np

from lga.model.lattice import neighbour_offset, opposite


def boundary_flux(cells, periodic: bool = True) -> np.ndarray:
    """Net downward crossings of the boundary above each row, in the step ending at a grid.

    The per-row version of :func:`lga.analysis.flux.vertical_flux` (same reasoning: a particle in
    moving channel ``d`` of cell ``x`` whose source cell ``x - e_d`` is fluid streamed from it in
    that step). A move from row ``r - 1`` into row ``r`` crosses boundary ``r`` downward (+1); a
    move from row ``r + 1`` into row ``r`` crosses boundary ``r + 1`` upward (-1).

    Parameters
    ----------
    cells : array_like of uint8, shape (..., H, W)
        Byte grids (bit ``d`` = channel ``d``, bit 7 = solid), each taken right after a step.
    periodic : bool
        Rows wrap (the pipe): boundary 0 lies between rows ``H - 1`` and 0. Otherwise boundary
        0 is the top edge, where nothing crosses.

    Returns
    -------
    ndarray of int64, shape (..., H)
        ``F[..., r]``: particles that crossed from row ``r - 1`` to row ``r`` minus those that
        crossed back. ``F.sum(-1) / H`` is :func:`lga.analysis.flux.vertical_flux` on a ring.
    """
    x = np.asarray(cells)
    if x.dtype != np.uint8 or x.ndim < 2:
        raise ValueError(f"cells must be uint8 byte grids (..., H, W); got {x.dtype}, {x.shape}")
    H, W = x.shape[-2:]
    fluid = 1 - (x >> 7)
    out = np.zeros(x.shape[:-1], dtype=np.int64)
    # one pass per direction and column parity (the source offset is the same for all the
    # columns of one parity), on every row and grid at once
    for d in range(1, 7):
        for parity in (0, 1):
            dr, dc = neighbour_offset(opposite(d), parity)
            cols = np.arange(parity, W, 2)
            cols = cols[(cols + dc >= 0) & (cols + dc < W)]
            if dr == 0 or cols.size == 0:
                continue  # stays in its row index, or its source is off the grid (reflected)
            src = fluid[..., :, cols + dc]  # fluid at (r, source column)
            if periodic:
                src = np.roll(src, -dr, axis=-2)  # fluid at (r + dr, source column)
            else:
                shifted = np.zeros_like(src)  # a source above the top or below the bottom
                if dr == -1:
                    shifted[..., 1:, :] = src[..., :-1, :]
                else:
                    shifted[..., :-1, :] = src[..., 1:, :]
                src = shifted
            moved = (((x[..., :, cols] >> d) & 1) & src).sum(axis=-1, dtype=np.int64)
            if dr == -1:  # came from the row above: boundary r, downward
                out += moved
            else:  # came from the row below: boundary r + 1, upward
                out -= np.roll(moved, 1, axis=-1)
    return out


def vertical_flux(cells, periodic: bool = True) -> np.ndarray:
    """Particles crossing a row boundary per step, from byte grids taken right after a step.

    A particle in moving channel ``d`` of cell ``x`` after a step either streamed into ``x``
    from its source cell (the neighbour of ``x`` in direction ``d + 3``) during that step, or
    was reflected in ``x`` (bounce-back, or a mirror, which the model allows only when the
    neighbour behind the new direction is solid). So a particle whose source is fluid moved
    from the source to ``x``; one whose source is solid (bit 7: wall or locked cell) or off the
    grid did not move; a rest particle did not move. The step's signed row-boundary crossings
    are therefore exact: ``sum (r - r_source)`` over the moving particles with a fluid source
    (``+1`` for a move down into the next row, ``-1`` up, ``0`` for a diagonal move that stays
    in its row index; on this lattice half of the diagonal moves change the row index).

    Parameters
    ----------
    cells : array_like of uint8, shape (..., H, W)
        Byte grids (bit ``d`` = channel ``d``, bit 7 = solid) as written by ``lga run
        --snapshots``, each taken right after a step.
    periodic : bool
        Rows wrap top to bottom (the pipe): there are ``H`` row boundaries; otherwise ``H - 1``
        and sources off the grid do not count.

    Returns
    -------
    ndarray of float, shape (...)
        Net downward crossings per row boundary in the step that ended at each grid (positive
        = along gravity): the mean flux ``J`` through a row, in particles per step. Exact for
        that step; the mean over grids sampled at steady state is an unbiased estimate of the
        mean flux.
    """
    x = np.asarray(cells)
    if x.dtype != np.uint8 or x.ndim < 2:
        raise ValueError(f"cells must be uint8 byte grids (..., H, W); got {x.dtype}, {x.shape}")
    return crossings_flux(boundary_flux(x, periodic), periodic)


def crossings_flux(crossings, periodic: bool = True) -> np.ndarray:
    """:func:`vertical_flux` from the row-boundary crossings :func:`boundary_flux` gives
    (shape (..., H)): their sum over the boundaries, per boundary (``H`` on a ring, else
    ``H - 1``), for a caller that needs the crossings themselves as well."""
    F = np.asarray(crossings)
    H = F.shape[-1]
    return F.sum(axis=-1) / float(H if periodic else H - 1)
