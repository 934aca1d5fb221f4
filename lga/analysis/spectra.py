"""Spectra of the density of a block of rows: the series, its Welch spectrum, its exponent.

* :func:`segment_density`: the mean density of a block of rows of a space-time diagram
  ``rho[t, y]`` (one run; conventions as in :mod:`lga.analysis.waves`) as a time series;
* :func:`power_spectrum`: its one-sided Welch spectrum;
* :func:`spectrum_exponent`: the exponent ``alpha`` of ``P(f) ~ f**(-alpha)``, with a standard
  error corrected for the correlation of neighbouring Welch bins.

Only numpy and scipy are used.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy import signal

from lga.analysis.spacetime import as_spacetime, check_dt

__all__ = ["SpectrumFit", "power_spectrum", "segment_density", "spectrum_exponent"]


class SpectrumFit(NamedTuple):
    """Result of :func:`spectrum_exponent`: ``P(f) ~ amplitude * f**(-alpha)``.

    Attributes
    ----------
    alpha : float
        Fitted exponent.
    stderr : float
        Its least-squares standard error in log-log, corrected for the correlation of
        neighbouring Welch bins (see :func:`spectrum_exponent`).
    amplitude : float
        Fitted prefactor (power at f = 1 in the units of ``power``).
    n : int
        Number of frequencies used.
    """

    alpha: float
    stderr: float
    amplitude: float
    n: int


def segment_density(rho, rows) -> np.ndarray:
    """Mean density over a block of rows, as a time series.

    Parameters
    ----------
    rho : array_like, shape (T, H)
        Density per row and record.
    rows : slice, array_like of int or array_like of bool
        The rows: a slice (``slice(80, 120)``), row indices (negative ones count from the
        bottom; pass ``np.arange(190, 210) % H`` for a block across the seam of a ring) or a
        boolean mask of length ``H``.

    Returns
    -------
    ndarray of float, shape (T,)
        Unweighted mean of the selected rows' densities: the density of the block when its
        rows have equal numbers of fluid cells (as in the pipe).
    """
    x = as_spacetime(rho, min_steps=1)
    if isinstance(rows, slice):
        sel = x[:, rows]
    else:
        idx = np.asarray(rows)
        if idx.dtype == bool:
            if idx.shape != (x.shape[1],):
                raise ValueError(f"a boolean rows mask needs length {x.shape[1]}")
        elif not np.issubdtype(idx.dtype, np.integer):
            raise ValueError(f"rows must be a slice, integers or booleans; got {idx.dtype}")
        sel = x[:, idx]
    if sel.shape[1] == 0:
        raise ValueError("rows selects no row")
    return sel.mean(axis=1)


def power_spectrum(
    series,
    dt: float = 1.0,
    nperseg: int | None = None,
    window: str = "hann",
    detrend: str = "constant",
) -> tuple[np.ndarray, np.ndarray]:
    """One-sided power spectral density by Welch's method (``scipy.signal.welch``).

    Parameters
    ----------
    series : array_like, shape (..., N)
        Time series along the last axis (e.g. :func:`segment_density`), one value per record.
    dt : float, optional
        Steps between records; frequencies are in cycles per step.
    nperseg : int, optional
        Segment length; default ``min(N, 1024)``. Segments overlap by half.
    window : str, optional
        Window of each segment.
    detrend : {"constant", "linear"} or False, optional
        Detrending of each segment.

    Returns
    -------
    freqs : ndarray, shape (F,)
        Frequencies in cycles per step, from 0 to the Nyquist frequency ``1 / (2 dt)``.
    power : ndarray, shape (..., F)
        Power spectral density in (density units)^2 per (cycle per step); its integral over
        ``freqs`` is the variance of the (detrended) series.
    """
    x = np.asarray(series, dtype=float)
    if x.shape[-1] < 2 or not np.all(np.isfinite(x)):
        raise ValueError("series needs at least 2 finite values along its last axis")
    dt = check_dt(dt)
    n = x.shape[-1]
    seg = min(n, 1024) if nperseg is None else int(nperseg)
    if not 2 <= seg <= n:
        raise ValueError(f"nperseg must be in [2, {n}]; got {nperseg!r}")
    return signal.welch(x, fs=1.0 / dt, window=window, nperseg=seg, detrend=detrend, axis=-1)


def _bin_inflation(window) -> float:
    """``sqrt(1 + 2 sum_k rho_k)``: standard-error inflation of a least-squares fit through
    Welch estimates of consecutive frequency bins made with ``window``.

    ``rho_k`` is the correlation of two Welch estimates ``k`` bins apart for a locally flat
    spectrum, ``|sum_n w_n**2 exp(-2 pi i k n / N)|**2 / (sum_n w_n**2)**2`` (Hann: 4/9, 1/36,
    0, ...; factor 1.39), nearly independent of the segment length ``N`` (1024 here).
    """
    if window is None:
        return 1.0
    n = 1024
    w2 = signal.get_window(window, n) ** 2
    k = np.arange(1, 9)[:, None]
    rho = np.abs(np.exp(-2j * np.pi * k * np.arange(n) / n) @ w2) ** 2 / w2.sum() ** 2
    return float(np.sqrt(1.0 + 2.0 * rho.sum()))


def spectrum_exponent(
    freqs, power, fmin: float | None = None, fmax: float | None = None, window: str | None = "hann"
) -> SpectrumFit:
    """Exponent ``alpha`` of ``P(f) ~ f**(-alpha)`` by least squares in log-log.

    Fits ``log10 P = log10 A - alpha log10 f`` over the frequencies with
    ``fmin <= f <= fmax``, ``f > 0`` and ``P > 0``.

    Parameters
    ----------
    freqs, power : array_like, shape (F,)
        A spectrum, e.g. from :func:`power_spectrum`.
    fmin, fmax : float, optional
        Fit range (same units as ``freqs``); default all positive frequencies. Leave out the
        lowest few bins (``fmin`` of about ``5 / (nperseg dt)``): for steep spectra the window
        leaks power from below the first bin into them, which biases ``alpha`` up (by about
        0.01 for ``alpha = 2`` when they are kept).
    window : str or None, optional
        The window the Welch spectrum was made with (:func:`power_spectrum`'s default
        ``"hann"``), used to correct the standard error for the correlation of neighbouring
        bins; ``None`` for independent frequencies.

    Returns
    -------
    SpectrumFit
        ``alpha``, its standard error ``stderr``, the prefactor ``amplitude`` and the number of
        frequencies ``n``.

    Notes
    -----
    ``stderr`` is the ordinary least-squares standard error from the residuals, multiplied by
    ``sqrt(1 + 2 sum_k rho_k)`` where ``rho_k`` is the correlation of Welch estimates ``k``
    bins apart for ``window`` (a Hann window spreads each frequency over neighbouring bins;
    the factor is 1.39). Without it the error is understated by that factor. The correction
    assumes ``freqs`` are the consecutive bins of one Welch spectrum and that the spectrum is
    smooth on the scale of a few bins. Runs of a simulation are independent; the spread of
    ``alpha`` over runs (:func:`lga.analysis.waves.velocity_ci`) is the safest error bar.
    """
    f = np.asarray(freqs, dtype=float).ravel()
    p = np.asarray(power, dtype=float).ravel()
    if f.shape != p.shape:
        raise ValueError(f"freqs and power differ in shape: {f.shape} vs {p.shape}")
    lo = -np.inf if fmin is None else float(fmin)
    hi = np.inf if fmax is None else float(fmax)
    keep = (f > 0) & (f >= lo) & (f <= hi) & (p > 0) & np.isfinite(p)
    n = int(keep.sum())
    if n < 3:
        raise ValueError(f"need at least 3 positive frequencies with P > 0 in range; got {n}")
    lx, ly = np.log10(f[keep]), np.log10(p[keep])
    xm = lx.mean()
    sxx = float(np.sum((lx - xm) ** 2))
    slope = float(np.sum((lx - xm) * (ly - ly.mean())) / sxx)
    icpt = float(ly.mean() - slope * xm)
    resid = ly - (icpt + slope * lx)
    stderr = float(np.sqrt(np.sum(resid**2) / (n - 2) / sxx)) * _bin_inflation(window)
    return SpectrumFit(-slope, stderr, float(10.0**icpt), n)
