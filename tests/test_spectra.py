"""Tests for lga.analysis.spectra: the segment density, the Welch spectrum and its exponent.

Inputs are synthetic series with known spectra and fixed seeds; each tolerance is derived from
the statistics of the quantity checked (stated next to it).
"""

import numpy as np
import pytest

from lga.analysis.spectra import power_spectrum, segment_density, spectrum_exponent


def powerlaw_noise(alpha, n, rng):
    """Gaussian noise with P(f) ~ f^-alpha: white noise shaped by f^(-alpha / 2) in Fourier
    space (mean removed)."""
    w = np.fft.rfft(rng.standard_normal(n))
    f = np.fft.rfftfreq(n)
    g = np.zeros_like(f)
    g[1:] = f[1:] ** (-alpha / 2)
    return np.fft.irfft(w * g, n=n)


@pytest.mark.parametrize("alpha", [4 / 3, 2.0])
def test_spectrum_exponent_recovers_power_law(alpha):
    """One series of 2^15 steps, Welch segments of 1024, fit over [0.005, 0.2] cycles per step
    (lowest 5 bins left out: leakage). The exponent must lie within 4 standard errors."""
    rng = np.random.default_rng(6)
    f, p = power_spectrum(powerlaw_noise(alpha, 2**15, rng), nperseg=1024)
    fit = spectrum_exponent(f, p, fmin=0.005, fmax=0.2)
    assert fit.n == 199
    assert 0.005 < fit.stderr < 0.05
    assert abs(fit.alpha - alpha) < 4 * fit.stderr


def test_spectrum_exponent_error_is_calibrated():
    """Over 60 independent series (30 per exponent), z = (alpha_hat - alpha) / stderr must have
    mean square 1. For 60 values of chi^2_1 the mean has standard deviation sqrt(2 / 60) = 0.18,
    so [0.5, 1.55] is a 3-sigma window. The plain least-squares error ignores the correlation of
    neighbouring Hann-window bins and would give about 1.39^2 = 1.9: outside."""
    rng = np.random.default_rng(7)
    z = []
    for alpha in (4 / 3, 2.0):
        for _ in range(30):
            f, p = power_spectrum(powerlaw_noise(alpha, 2**14, rng), nperseg=512)
            fit = spectrum_exponent(f, p, fmin=0.01, fmax=0.2)
            z.append((fit.alpha - alpha) / fit.stderr)
    assert 0.5 < np.mean(np.square(z)) < 1.55


def test_power_spectrum_of_white_noise():
    """White noise of variance 4: flat spectrum (alpha = 0 within 4 standard errors) at the
    one-sided level 2 var dt = 8 per (cycle per step); its integral is the variance (Welch
    averages ~60 segments of 512: relative error ~ 1 / sqrt(60 * 256) < 1 %; 3 % allowed)."""
    x = 2.0 * np.random.default_rng(8).standard_normal(2**14)
    f, p = power_spectrum(x, nperseg=512)
    assert f[0] == 0 and f[-1] == pytest.approx(0.5)
    fit = spectrum_exponent(f, p)
    assert abs(fit.alpha) < 4 * fit.stderr
    assert np.mean(p[1:-1]) == pytest.approx(8.0, rel=0.03)
    assert np.sum(p) * (f[1] - f[0]) == pytest.approx(4.0, rel=0.03)
    f2, p2 = power_spectrum(x[::2], dt=2, nperseg=256)
    assert f2[-1] == pytest.approx(0.25)  # Nyquist of records 2 steps apart


def test_segment_density():
    rho = np.arange(12.0).reshape(3, 4)  # 3 steps, 4 rows
    assert segment_density(rho, slice(1, 3)).tolist() == [1.5, 5.5, 9.5]
    assert segment_density(rho, np.array([3, 0])).tolist() == [1.5, 5.5, 9.5]  # across the seam
    assert segment_density(rho, [True, False, False, True]).tolist() == [1.5, 5.5, 9.5]
    with pytest.raises(ValueError):
        segment_density(rho, slice(2, 2))
