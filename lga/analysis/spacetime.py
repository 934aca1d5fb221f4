"""Space-time arrays of one run: the input checks and the row-wise mask operations that
:mod:`lga.analysis.waves`, :mod:`lga.analysis.spectra` and :mod:`lga.analysis.plugs` share.

A space-time array ``x[t, y]`` holds one number per record ``t`` and row ``y`` (row 0 at the
top, the row index growing downward). On a ring (``periodic=True``, the pipe) row ``H - 1`` is
followed by row 0; on an open column (a band of a hopper) the rows end at 0 and ``H - 1``.
Only numpy is used.
"""

from __future__ import annotations

import numpy as np

__all__ = ["as_spacetime", "check_dt", "opening", "shift_mask"]


def as_spacetime(rho, min_steps: int = 2) -> np.ndarray:
    """``rho`` as a finite 2-D float array of shape ``(T, H)`` (records, rows), checked.

    Parameters
    ----------
    rho : array_like, shape (T, H)
        One number per record and row (a row density, an occupancy, a smooth field).
    min_steps : int, optional
        Fewest records accepted.

    Returns
    -------
    ndarray of float, shape (T, H)

    Raises
    ------
    ValueError
        If ``rho`` is not 2-D, has fewer than ``min_steps`` records or fewer than 3 rows, or
        holds NaN or infinite values.
    """
    x = np.asarray(rho, dtype=float)
    if x.ndim != 2:
        raise ValueError(f"rho must be 2-D (steps, rows); got shape {x.shape}")
    if x.shape[0] < min_steps or x.shape[1] < 3:
        raise ValueError(f"rho needs at least {min_steps} steps and 3 rows; got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("rho contains NaN or infinite values")
    return x


def check_dt(dt: float) -> float:
    """``dt``, the steps between consecutive records, as a float, checked to be positive and
    finite (else ValueError)."""
    dt = float(dt)
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a positive number of steps; got {dt!r}")
    return dt


def shift_mask(mask: np.ndarray, k: int, periodic: bool, fill: bool) -> np.ndarray:
    """``out[:, y] = mask[:, y + k]`` (rolled on a ring, ``fill`` outside an open column).

    Parameters
    ----------
    mask : ndarray, shape (T, H)
        Usually a boolean mask per record and row.
    k : int
        Rows to shift by, ``|k| < H``; positive takes the value from ``k`` rows below.
    periodic : bool
        Rows form a ring (``numpy.roll``) or an open column.
    fill : bool
        On an open column, the value of the rows whose source ``y + k`` lies outside.

    Returns
    -------
    ndarray, shape (T, H), of the dtype of ``mask``
    """
    if periodic:
        return np.roll(mask, -k, axis=1)
    out = np.full_like(mask, fill)
    H = mask.shape[1]
    if k >= 0:
        out[:, : H - k] = mask[:, k:]
    else:
        out[:, -k:] = mask[:, : H + k]
    return out


def opening(mask: np.ndarray, w: int, periodic: bool, outside: bool) -> np.ndarray:
    """Remove the runs of True shorter than ``w`` (1-D morphological opening along rows).

    An erosion by ``w`` rows followed by a dilation by ``w`` rows, row by row: a run of at
    least ``w`` consecutive True rows is kept whole, a shorter one becomes False. Its
    complement, ``~opening(~mask, w, ...)``, closes the gaps shorter than ``w`` (a closing).

    Parameters
    ----------
    mask : ndarray of bool, shape (T, H)
    w : int
        Shortest run kept, in rows; ``w <= 1`` returns ``mask`` itself.
    periodic : bool
        Rows form a ring or an open column.
    outside : bool
        The value assumed beyond the ends of an open column: with ``True`` a run touching an
        end continues outside and is kept whatever its length inside.

    Returns
    -------
    ndarray of bool, shape (T, H)
    """
    if w <= 1:
        return mask
    ero = mask.copy()
    for j in range(1, w):
        ero &= shift_mask(mask, j, periodic, outside)
    out = ero.copy()
    for j in range(1, w):
        out |= shift_mask(ero, -j, periodic, False)
    if not periodic and outside:
        # a run touching an end continues outside: keep it whatever its length inside
        out |= mask & _touching_ends(mask)
    return out


def _touching_ends(mask: np.ndarray) -> np.ndarray:
    """True on the runs of True that touch row 0 or row H - 1."""
    top = np.cumprod(mask, axis=1).astype(bool)
    bottom = np.cumprod(mask[:, ::-1], axis=1)[:, ::-1].astype(bool)
    return top | bottom
