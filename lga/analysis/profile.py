"""The profile-likelihood interval of one parameter: a grid, a bounded refinement, root-found edges.

A model with one parameter of interest ``theta`` (the others maximised out for each ``theta``)
has a *profile cost* ``cost(theta)``: ``-2 ln L`` or a chi-square, or ``-ln L`` with half the
threshold. Its minimum is the estimate, and the interval is the set

    ``{theta : cost(theta) - min cost <= threshold}``,

``threshold = chi2_{1, confidence}`` for ``-2 ln L`` (Wilks), times a small-sample factor where
the caller wants one. :func:`profile_interval` evaluates the cost on a grid over the bounded
search range, refines the smallest grid value by a bounded scalar search between its two grid
neighbours, and finds each edge by ``scipy.optimize.brentq`` in a bracket where the excess
``cost - min - threshold`` changes sign. Where the cost stays within the threshold up to an end
of the grid, that side is *open*: the bound is the grid's end, and the result says so.

Only numpy and scipy are used.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from scipy import optimize

__all__ = ["EDGES", "ProfileInterval", "profile_interval"]

#: the ways of bracketing the edges (see :func:`profile_interval`)
EDGES = ("nearest", "hull", "ends")


class ProfileInterval(NamedTuple):
    """Result of :func:`profile_interval`.

    Attributes
    ----------
    estimate : float
        The minimiser of the cost (the refined point, or the best grid point where the
        refinement found nothing lower).
    low, high : float
        The interval; an open side gives the grid's end (``grid[0]`` or ``grid[-1]``).
    low_open, high_open : bool
        Whether that side stayed within the threshold up to the end of the grid (no edge).
    minimum : float
        The cost at ``estimate``.
    index : int
        Grid index of the smallest grid value (0 or ``len(grid) - 1``: the minimum is at an
        end of the search range).
    values : ndarray of float
        The cost at every grid point.
    """

    estimate: float
    low: float
    high: float
    low_open: bool
    high_open: bool
    minimum: float
    index: int
    values: np.ndarray


def profile_interval(
    cost: Callable[[float], float],
    grid,
    threshold: float,
    *,
    values=None,
    xatol: float = 1e-8,
    xtol: float = 2e-12,
    edges: str = "nearest",
) -> ProfileInterval:
    """Minimum of a one-parameter profile cost and its interval ``cost - min <= threshold``.

    Parameters
    ----------
    cost : callable
        ``cost(theta) -> float``: the profile cost at one parameter value, smaller is better
        (``-2 ln L`` maximised over the other parameters, a chi-square, or ``-ln L``).
    grid : array_like of float, shape (G,)
        Increasing parameter values spanning the search range (its ends are the range's).
    threshold : float
        Largest excess of the cost over its minimum inside the interval, e.g.
        ``scipy.stats.chi2.ppf(confidence, 1)`` for ``-2 ln L`` (half of it for ``-ln L``).
    values : array_like of float, shape (G,), optional
        The cost at ``grid`` where the caller has it already (e.g. computed vectorised);
        default ``[cost(g) for g in grid]``.
    xatol : float, optional
        Absolute tolerance of the bounded refinement (``scipy.optimize.minimize_scalar``,
        ``method="bounded"``) between the grid neighbours of the smallest grid value.
    xtol : float, optional
        Absolute tolerance of each edge's ``scipy.optimize.brentq`` (its default 2e-12).
    edges : {"nearest", "hull", "ends"}, optional
        The bracket of each edge. All three give the same interval (to the root finder's
        tolerance) for a cost with one minimum; they differ in the bracket, and so in the
        last digits, and in which crossing they take when the cost dips below the threshold
        more than once:

        ``"nearest"``
            walk the grid outward from the smallest grid value to the first point outside;
            the edge lies between the estimate and that point (the crossing nearest the
            estimate).
        ``"hull"``
            the outermost grid points inside the interval; the edge lies between each and
            its outer neighbour (the hull of the set of points inside).
        ``"ends"``
            no grid walk: the edge lies between the estimate and the end of the grid, if the
            cost there is outside.

    Returns
    -------
    ProfileInterval
        ``low <= estimate <= high`` whenever the cost is continuous.

    Raises
    ------
    ValueError
        For an unknown ``edges``, or ``values`` not of the grid's shape.
    """
    if edges not in EDGES:
        raise ValueError(f"edges must be one of {EDGES}; got {edges!r}")
    grid = np.asarray(grid, dtype=float)
    vals = np.array([cost(g) for g in grid]) if values is None else np.asarray(values, float)
    if vals.shape != grid.shape:
        raise ValueError(f"values have shape {vals.shape}, the grid {grid.shape}")
    last = grid.size - 1
    i = int(np.argmin(vals))
    res = optimize.minimize_scalar(
        cost,
        bounds=(grid[max(i - 1, 0)], grid[min(i + 1, last)]),
        method="bounded",
        options={"xatol": xatol},
    )
    if res.fun <= vals[i]:
        est, minimum = float(res.x), float(res.fun)
    else:
        est, minimum = float(grid[i]), float(vals[i])

    def excess(x):
        return cost(x) - minimum - threshold

    def root(a, b):
        return float(optimize.brentq(excess, a, b, xtol=xtol))

    outside = vals - minimum > threshold
    low = high = None
    if edges == "nearest":
        below = np.flatnonzero(outside[:i])
        above = np.flatnonzero(outside[i + 1 :])
        if below.size:
            low = root(grid[below[-1]], est)
        if above.size:
            high = root(est, grid[i + 1 + above[0]])
    elif edges == "hull":
        inside = np.flatnonzero(vals - minimum <= threshold)
        if inside.size and inside[0] > 0:
            low = root(grid[inside[0] - 1], grid[inside[0]])
        if inside.size and inside[-1] < last:
            high = root(grid[inside[-1]], grid[inside[-1] + 1])
    else:
        if est > grid[0] and outside[0]:
            low = root(grid[0], est)
        if est < grid[last] and outside[last]:
            high = root(est, grid[last])
    return ProfileInterval(
        est,
        float(grid[0]) if low is None else low,
        float(grid[last]) if high is None else high,
        low is None,
        high is None,
        minimum,
        i,
        vals,
    )
