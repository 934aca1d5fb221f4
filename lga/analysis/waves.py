"""Density waves in space-time diagrams: speed, coherence, shocks and packing fronts.

The wave functions take the space-time density of **one run** as a float array ``rho`` of shape
``(T, H)``: ``rho[t, y]`` is the density of row ``y`` (particles / fluid cells of the row) at
record ``t`` (checked by :func:`lga.analysis.spacetime.as_spacetime`). Row 0 is the top and the
row index grows downward, along gravity; consecutive records are ``dt`` steps apart (``dt = 1``
when every step is recorded). Velocities are in **rows per step** and positive **downward**: a
pattern falling freely moves at ``+1``, a shock travelling up the pipe has a negative velocity.
``periodic=True`` treats the rows as a ring (the pipe, wrapped top to bottom);
``periodic=False`` treats them as an open column (a band of a hopper), where shifted copies
overlap only partly.

* :func:`spacetime_correlation` and :func:`wave_velocity`: the normalised space-time
  cross-correlation of the density fluctuations and the speed of its ridge;
* :func:`ridge_coherence`: how much of a travelling pattern survives a long time lag;
* :func:`count_shocks` and :func:`shock_trend`: high-density segments per step (merging shocks);
* :func:`velocity_ci`: a bootstrap confidence interval over runs (seeds) for any per-run number;
* :func:`front_position` and :func:`front_speed`: the lower edge of a packing, from a row
  *occupancy* of shape ``(T, H)``, and the speed of that edge from its position series.

The spectra of the density of a block of rows are in :mod:`lga.analysis.spectra`; the pipe's
measurement protocol built on both is :func:`lga.studies.pipe.pipe_wave_summary` (settings in
:mod:`lga.analysis.protocol`). At import only numpy and scipy are loaded;
:func:`velocity_ci` loads :mod:`lga.analysis.stats` (and with it pandas) when first called.
Nothing here needs the simulator.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy import fft as sfft
from scipy import ndimage

from lga.analysis.spacetime import as_spacetime, check_dt, opening, shift_mask

__all__ = [
    "Front",
    "RunCI",
    "ShockTrend",
    "SpaceTimeCorrelation",
    "WaveVelocity",
    "count_shocks",
    "front_position",
    "front_speed",
    "ridge_coherence",
    "shock_trend",
    "spacetime_correlation",
    "velocity_ci",
    "wave_velocity",
]

_CENTER = ("both", "space", "time", "none")

#: Largest lag used by default: enough lags to fit a slope, small enough that the ridge
#: does not leave its lobe between two lags.
_DEFAULT_MAX_LAG = 50


# --------------------------------------------------------------------------------------------
# result types


class SpaceTimeCorrelation(NamedTuple):
    """Normalised space-time correlation of density fluctuations (:func:`spacetime_correlation`).

    Attributes
    ----------
    lags : ndarray of int, shape (L,)
        Time lags ``tau`` in records.
    shifts : ndarray of int, shape (S,)
        Row shifts ``s`` (positive = downward), increasing.
    r : ndarray of float, shape (L, S)
        ``r[i, j]``: correlation coefficient between ``d(t, y)`` and
        ``d(t + lags[i], y + shifts[j])`` (definition in :func:`spacetime_correlation`).
    """

    lags: np.ndarray
    shifts: np.ndarray
    r: np.ndarray


class WaveVelocity(NamedTuple):
    """Result of :func:`wave_velocity`.

    Attributes
    ----------
    velocity : float
        Ridge speed in rows per step, positive downward (``shift / (lag * dt)`` fitted by least
        squares through the origin). NaN only when ``status == "flat"``.
    lags : ndarray of int, shape (L,)
        The time lags (in records) whose ridge points were used.
    shifts : ndarray of float, shape (L,)
        The ridge: the unwrapped, sub-cell row shift of the correlation peak at each lag.
        Unwrapped means it may exceed ``H / 2`` (or ``H``) on a ring.
    peaks : ndarray of float, shape (L,)
        The correlation coefficient ``r`` at the integer ridge point of each lag (how strong the
        ridge is; compare with ``noise``).
    rms : float
        Root-mean-square residual of the fit, in rows. Ridge points of neighbouring lags are
        strongly correlated, so this is a goodness-of-fit measure, not a standard error: use the
        spread over independent runs (:func:`velocity_ci`) for the uncertainty.
    noise : float
        ``1 / sqrt((T - max lag) * H)``: the standard deviation of ``r`` for uncorrelated
        (white) fluctuations, as a scale for ``peaks``.
    status : str
        ``"ok"``; ``"lost"`` if the ridge left its search window before the last lag (the
        maximum fell on the window's edge), so only the lags before that were fitted;
        ``"range"`` likewise when, on an open column, the ridge reached ``max_shift``;
        ``"weak"`` (whatever happened later) if the ridge peak at the first lag is below
        ``5 * noise``: the speed is then probably meaningless; ``"flat"`` if the fluctuations
        are identically zero.
    """

    velocity: float
    lags: np.ndarray
    shifts: np.ndarray
    peaks: np.ndarray
    rms: float
    noise: float
    status: str


class ShockTrend(NamedTuple):
    """Result of :func:`shock_trend`: mean shock count early and late in a run.

    Attributes
    ----------
    early, late : float
        Mean count over the first and the last ``fraction`` of the steps.
    change : float
        ``late - early`` (negative when shocks merge).
    n : int
        Number of steps averaged in each window.
    """

    early: float
    late: float
    change: float
    n: int


class RunCI(NamedTuple):
    """A mean over runs with its confidence interval (:func:`velocity_ci`).

    Attributes
    ----------
    estimate : float
        Mean of the per-run values (NaN only when ``n == 0``).
    low, high : float
        Interval bounds, ``low <= estimate <= high`` (NaN only when ``n == 0``).
    n : int
        Number of values used.
    method : str
        ``"bootstrap-bca"``, ``"bootstrap-percentile"`` (when BCa is undefined),
        ``"degenerate"`` (all values equal: zero width), ``"single"`` (one value: zero width,
        no uncertainty can be estimated) or ``"empty"`` (no values).
    """

    estimate: float
    low: float
    high: float
    n: int
    method: str


# --------------------------------------------------------------------------------------------
# input checking and fluctuations


def _fluctuations(x: np.ndarray, center: str) -> np.ndarray:
    """Density fluctuation ``d`` of a (T, H) array (see :func:`spacetime_correlation`)."""
    if center not in _CENTER:
        raise ValueError(f"center must be one of {_CENTER}; got {center!r}")
    d = x.copy()
    if center in ("both", "time"):
        d -= d.mean(axis=0, keepdims=True)
    if center in ("both", "space"):
        d -= d.mean(axis=1, keepdims=True)
    if center == "none":
        d -= d.mean()
    return d


# --------------------------------------------------------------------------------------------
# space-time correlation and wave speed


def _correlation(d: np.ndarray, max_lag: int, periodic: bool, max_shift: int):
    """Raw sums C[tau, s] and the matching energies, for tau = 0..max_lag.

    Returns ``(shifts, r)`` with ``r`` of shape (max_lag + 1, len(shifts)).
    """
    T, H = d.shape
    ny = H if periodic else sfft.next_fast_len(H + max_shift, real=True)
    nt = sfft.next_fast_len(T + max_lag)
    F = sfft.rfft(d, n=ny, axis=1)  # spatial spectra, (T, ny // 2 + 1)
    G = sfft.fft(F, n=nt, axis=0)  # time transform, zero-padded: no wrap-around for tau <= max_lag
    X = sfft.ifft(G.conj() * G, axis=0)[: max_lag + 1]  # sum_t conj(F(t)) F(t + tau)
    C = sfft.irfft(X, n=ny, axis=1)  # C[tau, s mod ny] = sum_t sum_y d(t, y) d(t + tau, y + s)

    q = d * d
    qt = np.cumsum(q, axis=0)  # qt[t] = sum_{t' <= t} q[t']
    tau = np.arange(max_lag + 1)
    ea_rows = qt[T - 1 - tau]  # sum over t < T - tau, per row: (L, H)
    eb_rows = qt[T - 1] - np.vstack([np.zeros((1, H)), qt[:max_lag]])  # sum over t >= tau
    if periodic:
        shifts = np.arange(-(H // 2), H - H // 2)
        r_raw = C[:, shifts % H]
        ea = ea_rows.sum(axis=1)[:, None]
        eb = eb_rows.sum(axis=1)[:, None]
    else:
        shifts = np.arange(-max_shift, max_shift + 1)
        r_raw = C[:, shifts % ny]
        ca = np.concatenate([np.zeros((max_lag + 1, 1)), np.cumsum(ea_rows, axis=1)], axis=1)
        cb = np.concatenate([np.zeros((max_lag + 1, 1)), np.cumsum(eb_rows, axis=1)], axis=1)
        # overlap of rows: y in [max(0, -s), min(H, H - s)) for a, y + s for b
        lo = np.maximum(0, -shifts)
        hi = np.minimum(H, H - shifts)
        ea = ca[:, hi] - ca[:, lo]
        eb = cb[:, hi + shifts] - cb[:, lo + shifts]
    den = np.sqrt(ea * eb)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.where(den > 0, r_raw / np.where(den > 0, den, 1.0), 0.0)
    return shifts, np.clip(r, -1.0, 1.0)


def _max_shift(H: int, periodic: bool, max_shift) -> int:
    if max_shift is None:
        return H // 2
    m = int(max_shift)
    if m != max_shift or m < 1:
        raise ValueError(f"max_shift must be a positive integer; got {max_shift!r}")
    return min(m, H // 2) if periodic else min(m, H - 2)


def spacetime_correlation(
    rho,
    max_lag: int | None = None,
    periodic: bool = True,
    center: str = "both",
    max_shift: int | None = None,
) -> SpaceTimeCorrelation:
    """Normalised space-time correlation of the density fluctuations.

    The fluctuation ``d(t, y)`` is ``rho`` minus, with ``center="both"`` (default), the time
    mean of each row and the space mean of each step (plus the grand mean, so both are removed
    once): a stationary profile and a global density drift do not count as a pattern.
    ``"time"`` and ``"space"`` remove one of them, ``"none"`` only the grand mean. For each lag
    ``tau`` and shift ``s``::

        r(tau, s) = sum d(t, y) d(t + tau, y + s) / sqrt(sum d(t, y)**2 * sum d(t + tau, y + s)**2)

    with the sums over all ``t`` with ``0 <= t < T - tau`` and all rows ``y`` for which
    ``y + s`` is a row (taken modulo ``H`` when ``periodic``; on an open column only the
    overlapping rows count). By Cauchy-Schwarz ``-1 <= r <= 1``; ``r(tau, s) = 1`` for a pattern
    that is carried rigidly by ``s`` rows in ``tau`` records.

    Parameters
    ----------
    rho : array_like, shape (T, H)
        Density per row and record of one run (row 0 = top).
    max_lag : int, optional
        Largest lag in records (``lags = 0..max_lag``), below ``T``; default
        ``min(50, T - 1)``.
    periodic : bool, optional
        Rows form a ring (pipe) or an open column.
    center : {"both", "space", "time", "none"}, optional
        Which means to remove (above).
    max_shift : int, optional
        Open column only (a ring always gives all ``H`` shifts): largest ``|s|`` in rows.
        The default ``H // 2`` keeps at least half the rows in every overlap; at most ``H - 2``.

    Returns
    -------
    SpaceTimeCorrelation
        ``lags`` (L,), ``shifts`` (S,) and ``r`` (L, S). Where a sum of squares is zero, ``r``
        is 0.

    Notes
    -----
    Computed with FFTs along rows (circular, or zero-padded on an open column) and time
    (zero-padded), in O(T H log T) operations and memory for ``T * H`` complex numbers.
    """
    x = as_spacetime(rho)
    T, H = x.shape
    max_lag = min(_DEFAULT_MAX_LAG, T - 1) if max_lag is None else int(max_lag)
    if not 0 <= max_lag < T:
        raise ValueError(f"max_lag must be in [0, T - 1] = [0, {T - 1}]; got {max_lag}")
    m = _max_shift(H, periodic, max_shift)
    shifts, r = _correlation(_fluctuations(x, center), max_lag, periodic, m)
    return SpaceTimeCorrelation(np.arange(max_lag + 1), shifts, r)


def _lags(lags, T: int) -> np.ndarray:
    if lags is None:
        top = max(1, min(_DEFAULT_MAX_LAG, T // 4))
        return np.arange(1, top + 1)
    a = np.atleast_1d(np.asarray(lags))
    if a.ndim == 1 and a.size == 1 and not isinstance(lags, (list, tuple, np.ndarray)):
        a = np.arange(1, int(a[0]) + 1)  # an int n means lags 1..n
    if a.size == 0 or not np.all(a == np.round(a)):
        raise ValueError(f"lags must be positive integers; got {lags!r}")
    a = np.unique(a.astype(int))
    if a[0] < 1 or a[-1] >= T:
        raise ValueError(f"lags must lie in [1, T - 1] = [1, {T - 1}]; got {a[0]}..{a[-1]}")
    return a


def _subcell(rm: float, r0: float, rp: float) -> float:
    """Vertex offset of the parabola through (-1, rm), (0, r0), (1, rp), clipped to +-0.5."""
    den = rm - 2.0 * r0 + rp
    if den >= 0.0:  # not a strict maximum: no interpolation
        return 0.0
    return float(np.clip(0.5 * (rm - rp) / den, -0.5, 0.5))


def _lobe_halfwidth(row: np.ndarray, i0: int, periodic: bool) -> int:
    """Rows from peak index i0 to the first non-positive value of ``row``, on the nearer side."""
    n = row.size
    widths = []
    for step in (1, -1):
        k = 1
        while k < n:
            j = i0 + step * k
            if periodic:
                j %= n
            elif not 0 <= j < n:
                break
            if row[j] <= 0.0:
                break
            k += 1
        widths.append(k)
    return min(widths)


def wave_velocity(
    rho,
    lags=None,
    periodic: bool = True,
    dt: float = 1.0,
    center: str = "both",
    max_shift: int | None = None,
) -> WaveVelocity:
    """Speed of density waves from the ridge of the space-time correlation.

    For each lag ``tau`` the shift ``s`` maximising ``r(tau, s)`` (:func:`spacetime_correlation`)
    is found and refined to a fraction of a row by a parabola through the three integer shifts
    around it. The ridge is followed from the smallest lag up: the first lag takes the global
    maximum (over ``|s| <= max_shift``); each later lag searches only within ``w`` rows of the
    shift predicted by the speed fitted so far, where ``w`` is the half-width of the central
    lobe of ``r(first lag, .)`` (the distance from its peak to its first non-positive value,
    at least 2). This keeps the ridge on one wave crest (it cannot jump to the next crest of a
    train of waves), and on a ring it unwraps the shift, which may exceed half the ring or the
    whole ring at large lags. Finally ``shift(tau) = c * tau`` is fitted by least squares
    through the origin and ``velocity = c / dt``.

    Parameters
    ----------
    rho : array_like, shape (T, H)
        Density per row (row 0 = top, row index increasing downward) at ``T`` records of one run.
    lags : int or sequence of int, optional
        Time lags in records. An int ``n`` means ``1..n``; default ``1..min(50, T // 4)``.
        Small lags are best: the ridge is followed lag by lag, and a pattern that decorrelates
        leaves no ridge at large lags.
    periodic : bool, optional
        Rows form a ring (pipe, default) or an open column (band of a hopper).
    dt : float, optional
        Steps between consecutive records.
    center : {"both", "space", "time", "none"}, optional
        Which means to remove before correlating (see :func:`spacetime_correlation`). The
        default removes each row's time mean, so a frozen (time-independent) profile leaves
        only its noise; use ``"space"`` to see such a profile as a pattern at speed 0.
    max_shift : int, optional
        Largest ``|s|`` searched at the first lag (e.g. to exclude aliases when the speed is
        known to be small) and, on an open column, at any lag (status ``"range"`` when the
        ridge reaches it). Default ``H // 2``.

    Returns
    -------
    WaveVelocity
        ``velocity`` in rows per step (positive = downward, negative = upward), the ridge
        ``(lags, shifts, peaks)``, the fit's ``rms`` in rows, the white-noise scale ``noise`` and
        a ``status`` (see :class:`WaveVelocity`).

    Notes
    -----
    A pattern carried rigidly by an integer number of rows per record gives exactly that speed
    (the correlation peak is symmetric about an integer shift). For sub-cell speeds the
    parabola is biased toward the nearest integer shift (by up to a few hundredths of a row for
    a peak a few rows wide); the bias alternates in sign along the ridge and largely cancels in
    the fit over many lags.
    """
    x = as_spacetime(rho)
    T, H = x.shape
    dt = check_dt(dt)
    lag_arr = _lags(lags, T)
    m = _max_shift(H, periodic, max_shift)
    noise = 1.0 / np.sqrt((T - lag_arr[-1]) * H)
    d = _fluctuations(x, center)
    if not np.any(d):
        empty = np.zeros(0)
        return WaveVelocity(np.nan, lag_arr[:0], empty, empty, np.nan, float(noise), "flat")
    shifts, r_all = _correlation(d, int(lag_arr[-1]), periodic, m)
    r = r_all[lag_arr]
    n_s = shifts.size
    s0 = int(shifts[0])  # index i <-> shift s0 + i (non-periodic); on a ring, s mod H

    def value(i_row: int, s: int) -> float | None:
        if periodic:
            return float(r[i_row, (s - s0) % n_s])
        if -m <= s <= m:
            return float(r[i_row, s - s0])
        return None

    # first lag: global maximum over |s| <= max_shift
    i_first = int(np.argmax(np.where(np.abs(shifts) <= m, r[0], -np.inf)))
    peak_s = int(shifts[i_first])
    w = max(2, _lobe_halfwidth(r[0], i_first, periodic))
    if periodic:
        w = min(w, (H - 1) // 2)  # a window wider than the ring would see aliases of the peak

    used_lags, used_shifts, used_peaks = [], [], []
    status = "ok"
    for i_row, tau in enumerate(lag_arr):
        if i_row > 0:
            lam = np.asarray(used_lags, float)
            c_now = float(np.dot(lam, used_shifts) / np.dot(lam, lam))
            centre = int(np.rint(c_now * tau))
            cand = np.arange(centre - w, centre + w + 1)
            vals = [value(i_row, int(s)) for s in cand]
            ok = np.array([v is not None for v in vals])
            vv = np.array([v if v is not None else -np.inf for v in vals])
            k = int(np.argmax(vv))
            if not ok.any() or not (0 < k < cand.size - 1 and ok[k - 1] and ok[k + 1]):
                # the maximum sits on the edge of the window: not this crest's peak (or, on an
                # open column, the ridge runs out of the shifts that can be compared)
                status = "lost" if ok.all() else "range"
                break
            peak_s = int(cand[k])
        rm = value(i_row, peak_s - 1)
        r0 = value(i_row, peak_s)
        rp = value(i_row, peak_s + 1)
        frac = 0.0 if rm is None or rp is None else _subcell(rm, r0, rp)
        used_lags.append(int(tau))
        used_shifts.append(peak_s + frac)
        used_peaks.append(r0)

    lam = np.asarray(used_lags, float)
    sh = np.asarray(used_shifts, float)
    c = float(np.dot(lam, sh) / np.dot(lam, lam))
    rms = float(np.sqrt(np.mean((sh - c * lam) ** 2)))
    peaks = np.asarray(used_peaks, float)
    if peaks[0] < 5.0 * noise:
        status = "weak"
    return WaveVelocity(c / dt, lam.astype(int), sh, peaks, rms, float(noise), status)


# --------------------------------------------------------------------------------------------
# coherence along the ridge


def _shift_rows(b: np.ndarray, s: float) -> np.ndarray:
    """``b(t, y + s)`` on a ring for a real shift ``s``, by a Fourier phase (band-limited)."""
    H = b.shape[1]
    k = np.arange(H // 2 + 1)
    phase = np.exp(2j * np.pi * k * s / H)
    return sfft.irfft(sfft.rfft(b, axis=1) * phase, n=H, axis=1)


def ridge_coherence(
    rho,
    lag: int = 500,
    velocity: float | None = None,
    periodic: bool = True,
    dt: float = 1.0,
    center: str = "both",
) -> float:
    """Correlation of the density fluctuations with themselves ``lag`` records later, carried
    along the ridge of speed ``velocity``.

    With ``d`` the fluctuation of :func:`spacetime_correlation` (``center`` as there) and the
    shift ``s = velocity * lag * dt`` rows (not necessarily an integer)::

        R = sum a(t, y) b(t, y) / sqrt(sum a(t, y)**2 * sum b(t, y)**2)
        a(t, y) = d(t, y),   b(t, y) = d(t + lag, y + s),   0 <= t < T - lag.

    On a ring (``periodic``) ``d(t + lag, y + s)`` is the band-limited (Fourier) shift of the
    profile at ``t + lag`` by ``s`` rows, and the sums run over all rows. On an open column it is
    linear interpolation between rows ``y + floor(s)`` and ``y + floor(s) + 1``, and the sums
    run over the rows ``y`` for which both exist. ``-1 <= R <= 1``: ``R`` is about 1 for a
    pattern that is carried unchanged, about 0 (within a few ``1 / sqrt((T - lag) H)`` for
    white fluctuations) when nothing of it persists, and in between when it decays or
    disperses. Normalisation makes ``R`` blind to a uniform change of amplitude. On an open
    column the space mean of a step depends on which crests are inside the column, so removing
    it (``center="both"`` or ``"space"``) takes a little of the pattern away: a rigidly carried
    train of bumps then gives ``R`` of about 0.98-0.99 instead of 1; ``center="time"`` avoids
    that when the column's total density does not drift. Measurement
    noise that is uncorrelated from record to record (e.g. the binomial noise of a narrow row)
    caps ``R`` at the pattern's share of the variance; the ridge peak at lag 1,
    ``wave_velocity(rho).peaks[0]``, has the same cap, so ``R / peaks[0]`` is the persistence
    with that noise divided out.

    Parameters
    ----------
    rho : array_like, shape (T, H)
        Density per row and record of one run.
    lag : int, optional
        Time lag in records, ``1 <= lag < T``.
    velocity : float, optional
        Ridge speed in rows per step (positive downward). Default: :func:`wave_velocity` of
        ``rho`` with its default lags (and the same ``periodic``, ``dt`` and ``center``).
    periodic : bool, optional
        Ring or open column.
    dt : float, optional
        Steps between consecutive records.
    center : {"both", "space", "time", "none"}, optional
        Which means to remove first.

    Returns
    -------
    float
        ``R`` as defined above; 0.0 when either sum of squares is zero (nothing to correlate).
    """
    x = as_spacetime(rho)
    T, H = x.shape
    dt = check_dt(dt)
    lag = int(lag)
    if not 1 <= lag < T:
        raise ValueError(f"lag must be in [1, T - 1] = [1, {T - 1}]; got {lag}")
    if velocity is None:
        velocity = wave_velocity(x, periodic=periodic, dt=dt, center=center).velocity
        if not np.isfinite(velocity):
            return 0.0
    velocity = float(velocity)
    if not np.isfinite(velocity):
        raise ValueError(f"velocity must be finite; got {velocity!r}")
    d = _fluctuations(x, center)
    s = velocity * lag * dt
    a = d[: T - lag]
    b = d[lag:]
    if periodic:
        b = _shift_rows(b, s)
    else:
        i = int(np.floor(s))
        f = s - i
        lo, hi = max(0, -i), min(H, H - i - 1)  # rows y with y + i and y + i + 1 in the column
        if hi - lo < 1:
            raise ValueError(f"shift {s:.1f} rows leaves no overlap on an open column of {H}")
        a = a[:, lo:hi]
        b = (1.0 - f) * b[:, lo + i : hi + i] + f * b[:, lo + i + 1 : hi + i + 1]
    den = np.sqrt(np.sum(a * a) * np.sum(b * b))
    if den == 0.0:
        return 0.0
    return float(np.clip(np.sum(a * b) / den, -1.0, 1.0))


# --------------------------------------------------------------------------------------------
# shocks


def count_shocks(
    rho,
    threshold: float | None = None,
    min_width: int = 3,
    max_gap: int = 1,
    smooth: int = 1,
    periodic: bool = True,
) -> np.ndarray:
    """Number of high-density segments (shocks) at each record.

    Each profile is first averaged over ``smooth`` neighbouring rows (a centred moving average;
    ``smooth = 1``, the default, leaves it as it is). A row is then *dense* when its density
    exceeds ``threshold``. Dense runs shorter than ``min_width`` rows are dropped (a few noisy
    rows are not a shock), then gaps of at most ``max_gap`` rows between the remaining runs are
    bridged (a shock is not split by one noisy row), and the runs left are counted. Dropping
    before bridging means that noise cannot build a segment out of isolated dense rows. On a
    ring a run crossing the boundary between row ``H - 1`` and row 0 counts once, and a ring
    dense everywhere counts as one segment. On an open column a run touching an end counts if
    it has ``min_width`` rows inside the column, and a gap touching an end is never bridged.

    Parameters
    ----------
    rho : array_like, shape (T, H)
        Density per row and record of one run.
    threshold : float, optional
        Density above which a row is dense. Default: ``mean + 0.5 * std`` of the (smoothed)
        densities over all records and rows. For a two-level profile (dense shocks covering a
        fraction ``f`` of the rows, dilute elsewhere) this lies a fraction
        ``f + 0.5 * sqrt(f (1 - f))`` of the way from the dilute to the dense level, i.e.
        between them only while ``f`` is below 0.8; pass a threshold when shocks fill more.
        With the binomial noise of narrow rows (10 cells: standard deviation up to 0.16) use
        ``smooth = 3`` or more.
    min_width : int, optional
        Smallest segment counted, in rows (>= 1).
    max_gap : int, optional
        Longest gap bridged, in rows (>= 0; 0 bridges nothing).
    smooth : int, optional
        Width of the moving average in rows (odd, >= 1); wraps around on a ring, repeats the end
        rows on an open column.
    periodic : bool, optional
        Ring (pipe) or open column.

    Returns
    -------
    ndarray of int64, shape (T,)
        Segment count per record.
    """
    x = as_spacetime(rho, min_steps=1)
    min_width, max_gap, smooth = int(min_width), int(max_gap), int(smooth)
    if min_width < 1 or max_gap < 0:
        raise ValueError(f"need min_width >= 1 and max_gap >= 0; got {min_width}, {max_gap}")
    if smooth < 1 or smooth % 2 == 0:
        raise ValueError(f"smooth must be an odd number of rows >= 1; got {smooth}")
    if smooth > 1:
        x = ndimage.uniform_filter1d(x, smooth, axis=1, mode="wrap" if periodic else "nearest")
    if threshold is None:
        threshold = float(x.mean() + 0.5 * x.std())
    dense = opening(x > float(threshold), min_width, periodic, outside=False)
    if max_gap > 0:
        # closing = complement of the opening of the complement; beyond the ends of an open
        # column the complement is True (an infinitely long gap), so end gaps are never bridged
        dense = ~opening(~dense, max_gap + 1, periodic, outside=True)
    starts = dense & ~shift_mask(dense, -1, periodic, False)
    counts = starts.sum(axis=1).astype(np.int64)
    if periodic:
        counts[dense.all(axis=1)] = 1
    return counts


def shock_trend(counts, fraction: float = 0.1) -> ShockTrend:
    """Mean shock count in the first and the last ``fraction`` of a run.

    Parameters
    ----------
    counts : array_like, shape (T,)
        Output of :func:`count_shocks`.
    fraction : float, optional
        Share of the records in each window, in (0, 0.5]; at least one record each.

    Returns
    -------
    ShockTrend
        ``early``, ``late``, ``change = late - early`` and the window length ``n``.
    """
    c = np.asarray(counts, dtype=float).ravel()
    if c.size == 0:
        raise ValueError("counts is empty")
    if not 0.0 < fraction <= 0.5:
        raise ValueError(f"fraction must be in (0, 0.5]; got {fraction!r}")
    n = max(1, int(round(fraction * c.size)))
    early, late = float(c[:n].mean()), float(c[-n:].mean())
    return ShockTrend(early, late, late - early, n)


# --------------------------------------------------------------------------------------------
# aggregation over runs


def velocity_ci(
    values, confidence: float = 0.95, seed=0, n_resamples: int = 2000, nan_policy: str = "raise"
) -> RunCI:
    """Mean over runs of a per-run number (speed, coherence, exponent...) with a bootstrap CI.

    The interval comes from ``scipy.stats.bootstrap`` over the runs (BCa, or percentile where
    BCa is undefined), through :func:`lga.analysis.stats.mean_ci`, so it is the same method as the
    project's other intervals.

    Parameters
    ----------
    values : array_like
        One number per run (seed).
    confidence : float, optional
        Confidence level in (0, 1).
    seed : int, numpy.random.Generator or numpy.random.SeedSequence, optional
        Bootstrap seed; the same seed gives the same interval.
    n_resamples : int, optional
        Bootstrap resamples.
    nan_policy : {"raise", "omit"}, optional
        What to do with NaN values (e.g. the speed of a "flat" run): raise ValueError, or leave
        them out (``n`` counts the values kept).

    Returns
    -------
    RunCI
        ``(estimate, low, high, n, method)``. Fewer than two distinct values give an honest
        zero-width interval labelled ``"single"`` (one value) or ``"degenerate"`` (all equal);
        no values give NaN labelled ``"empty"``. Nothing warns or raises in these cases.
    """
    # imported here, not at the top: lga.analysis.stats loads pandas, which nothing else in
    # this module needs (lga.analysis.plugs and the pipe study import waves without it)
    from lga.analysis.stats import mean_ci

    x = np.asarray(values, dtype=float).ravel()
    if nan_policy not in ("raise", "omit"):
        raise ValueError(f"nan_policy must be 'raise' or 'omit'; got {nan_policy!r}")
    if np.any(np.isinf(x)):
        raise ValueError("values contain infinities")
    if np.any(np.isnan(x)):
        if nan_policy == "raise":
            raise ValueError("values contain NaN (pass nan_policy='omit' to leave them out)")
        x = x[~np.isnan(x)]
    if x.size == 0:
        return RunCI(np.nan, np.nan, np.nan, 0, "empty")
    ci = mean_ci(x, confidence=confidence, n_resamples=n_resamples, seed=seed)
    return RunCI(ci.estimate, ci.low, ci.high, int(x.size), ci.method)


# --------------------------------------------------------------------------------------------
# packing fronts


class Front(NamedTuple):
    """Speed of a packing's lower edge (:func:`front_speed`)."""

    speed: float  # rows per step, negative = the edge climbs
    r2: float  # coefficient of determination of the linear fit: 1 for a steady front
    n: int  # records used
    status: str  # "ok", or "too-few" when fewer than 5 records lie in the window


def front_position(occupancy, threshold: float = 0.6, smooth: int = 5, below: int | None = None):
    """Lowest row of a packing: per record, the largest row index whose (row-smoothed)
    occupancy exceeds ``threshold``; -1 where no row does.

    Parameters
    ----------
    occupancy : array_like, shape (T, H)
        Fraction of occupied cells per row of a band of columns (row 0 at the top).
    threshold : float
        Occupancy above which a row belongs to the packing (a settled packing holds 1).
    smooth : int
        Rows of the centred moving average applied first.
    below : int, optional
        Only rows ``< below`` are searched (leave out a funnel that stays crowded).
    """
    x = as_spacetime(occupancy, min_steps=1)
    if smooth > 1:
        x = ndimage.uniform_filter1d(x, smooth, axis=1, mode="nearest")
    if below is not None:
        x = x[:, :below]
    dense = x > threshold
    last = x.shape[1] - 1 - np.argmax(dense[:, ::-1], axis=1)
    return np.where(dense.any(axis=1), last, -1)


def front_speed(position, dt: float = 1.0, window: tuple[int, int] = (0, 10**9)) -> Front:
    """Linear fit of a front's row against time over the records with ``window[0] < row <
    window[1]`` (the front between two heights); ``r2`` says whether it moves steadily."""
    pos = np.asarray(position, dtype=float)
    t = np.arange(pos.size) * float(dt)
    sel = (pos > window[0]) & (pos < window[1])
    if sel.sum() < 5:
        return Front(float("nan"), float("nan"), int(sel.sum()), "too-few")
    slope, icpt = np.polyfit(t[sel], pos[sel], 1)
    resid = pos[sel] - (slope * t[sel] + icpt)
    tot = ((pos[sel] - pos[sel].mean()) ** 2).sum()
    r2 = 1.0 - (resid**2).sum() / tot if tot > 0 else 0.0
    return Front(float(slope), float(r2), int(sel.sum()), "ok")
