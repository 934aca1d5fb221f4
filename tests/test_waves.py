"""Tests for lga.analysis.waves: wave speed, ridge coherence, shock counts, per-run CIs, fronts.

All inputs are synthetic space-time diagrams with known answers and fixed seeds. Row 0 is the top
and the row index grows downward, so a pattern moving down has a positive speed. Each tolerance
is derived from the statistics of the quantity checked (stated next to it), so that a correct
implementation passes with margin and a biased or mis-scaled one fails.
"""

import warnings

import numpy as np
import pytest

from lga.analysis.waves import (
    RunCI,
    count_shocks,
    front_position,
    front_speed,
    ridge_coherence,
    shock_trend,
    spacetime_correlation,
    velocity_ci,
    wave_velocity,
)

T, H = 2000, 200


def bumps(
    c, T=T, H=H, sigma=3.0, centres=(20.0, 90.0, 150.0), amps=(1.0, 0.7, 0.5), noise=0.1, seed=0
):
    """Gaussian bumps of width ``sigma`` rows on a ring of ``H`` rows, carried at ``c`` rows
    per step, on a 0.5 background, plus white noise of standard deviation ``noise``."""
    rng = np.random.default_rng(seed)
    t = np.arange(T)[:, None]
    y = np.arange(H)[None, :]
    rho = np.full((T, H), 0.5)
    for y0, a in zip(centres, amps, strict=True):
        dy = (y - y0 - c * t + H / 2) % H - H / 2
        rho += a * np.exp(-0.5 * (dy / sigma) ** 2)
    return rho + noise * rng.standard_normal((T, H))


def speed_tolerance(res):
    """Error bound on the fitted speed from the ridge's own scatter.

    The fit is c = sum(tau s) / sum(tau^2). If every ridge point is off by at most e rows, the
    speed is off by at most e sum(tau) / sum(tau^2) (the worst case, errors of one sign at all
    lags: neighbouring lags share most of their data, so their errors are strongly correlated).
    With e = 5 x the rms residual of the fit (which also contains the sub-cell interpolation
    error) this is a 5-sigma bound; 1e-9 covers float rounding for an exact ridge.
    """
    lags = res.lags.astype(float)
    return 5.0 * res.rms * lags.sum() / (lags**2).sum() + 1e-9


# --------------------------------------------------------------------------------------------
# wave velocity


@pytest.mark.parametrize("c", [-0.2, -0.07, 0.5, 1.0, -0.37, 0.137, -1.37])
@pytest.mark.parametrize("noise", [0.0, 0.1])
def test_speed_of_travelling_bumps(c, noise):
    """Known speeds, integer and sub-cell, up and down. Over 2000 steps the bumps travel
    |c| T = 140 to 2740 rows, i.e. all but c = -0.07 wrap around the ring at least once."""
    res = wave_velocity(bumps(c, noise=noise))
    assert res.status == "ok"
    assert np.sign(res.velocity) == np.sign(c)
    assert abs(res.velocity - c) <= speed_tolerance(res)
    # and the bound is tight enough to mean something: a 2 % error in speed would fail it
    assert speed_tolerance(res) < 0.02 * abs(c)
    assert res.lags.tolist() == list(range(1, 51))  # default lags 1..50, none lost
    assert np.all(res.peaks > 5 * res.noise)


def test_speed_is_unbiased_in_heavy_noise():
    """Noise of 0.5 (the bumps' peak is 1, 0.7 and 0.5) at a slow upward speed: over 6 noise
    seeds the mean speed lies within 4 standard errors (from the spread of the seeds) of the
    truth, and that standard error is below 1 % of the speed."""
    v = np.array([wave_velocity(bumps(-0.07, noise=0.5, seed=s)).velocity for s in range(6)])
    se = v.std(ddof=1) / np.sqrt(v.size)
    assert se < 0.01 * 0.07
    assert abs(v.mean() + 0.07) < 4 * se


def test_speed_unwraps_shifts_beyond_half_the_ring():
    """At lags up to 300 a pattern at +1 (or -0.9) row per step moves by more than H / 2 (and
    for +1 by more than H): the ridge is followed lag by lag, so its shifts are unwrapped."""
    res = wave_velocity(bumps(1.0, noise=0.1), lags=300)
    assert res.status == "ok"
    assert res.shifts[-1] == pytest.approx(300.0, abs=0.5)  # 0.5: within the sub-cell step
    assert abs(res.velocity - 1.0) <= speed_tolerance(res)
    res = wave_velocity(bumps(-0.9, noise=0.1), lags=np.arange(10, 160, 10))
    assert res.status == "ok"
    assert res.shifts[-1] == pytest.approx(-135.0, abs=0.5)
    assert abs(res.velocity + 0.9) <= speed_tolerance(res)


def test_train_of_equal_bumps_does_not_alias():
    """Five equal bumps 40 rows apart: the correlation has equal crests every 40 rows. The ridge
    search stays within the central lobe, so at lags where the shift passes 20 rows (half the
    spacing, c = -0.5 at lag 40+) it does not jump to the neighbouring crest."""
    rho = bumps(-0.5, centres=(0.0, 40.0, 80.0, 120.0, 160.0), amps=(1,) * 5, noise=0.1)
    res = wave_velocity(rho, lags=100)
    assert res.status == "ok"
    assert res.shifts[-1] == pytest.approx(-50.0, abs=0.5)
    assert abs(res.velocity + 0.5) <= speed_tolerance(res)


def test_free_fall_is_exactly_one_row_per_step():
    """A rigid random pattern (binomial densities of 10-cell rows) falling one row per step, over
    a number of steps that is not a multiple of H (so the row time means are not flat): the ridge
    sits on integer shifts with a symmetric peak, so the speed is 1 to rounding."""
    rng = np.random.default_rng(1)
    base = rng.binomial(10, 0.85, H) / 10
    rho = np.array([np.roll(base, t) for t in range(3000)])
    res = wave_velocity(rho)  # 15 laps: every row sees the same values, time means are flat
    assert res.status == "ok" and res.velocity == pytest.approx(1.0, abs=1e-12)
    # 2345 steps: the row time means differ a little and leave the peak very slightly
    # asymmetric (measured error 2e-9); 1e-6 is still far below any physical resolution
    res = wave_velocity(rho[:2345])
    assert res.status == "ok" and res.velocity == pytest.approx(1.0, abs=1e-6)
    # recorded every 5 steps: 5 rows per record, still 1 row per step
    res5 = wave_velocity(rho[::5], dt=5)
    assert res5.velocity == pytest.approx(1.0, abs=1e-9)
    assert res5.shifts[:3] == pytest.approx([5.0, 10.0, 15.0], abs=1e-9)


def test_dt_converts_records_to_steps():
    """Bumps at -0.2 rows per step recorded every 4 steps move -0.8 rows per record."""
    rho = bumps(-0.2, T=4 * 800, noise=0.1)[::4]
    res = wave_velocity(rho, dt=4)
    assert abs(res.velocity + 0.2) <= speed_tolerance(res) / 4
    assert wave_velocity(rho).velocity == pytest.approx(4 * res.velocity)


def test_stationary_patterns_have_zero_speed():
    """A profile whose amplitude wanders in time (survives the removal of row means) and a frozen
    profile seen with center="space" both give 0; with the default centring the frozen profile is
    removed and what is left is noise, which the status says."""
    rng = np.random.default_rng(2)
    y = np.arange(H)
    prof = np.exp(-0.5 * ((y - 60) / 4.0) ** 2)
    amp = 0.05 * np.cumsum(rng.standard_normal(T))
    breathing = 0.5 + amp[:, None] * prof + 0.1 * rng.standard_normal((T, H))
    res = wave_velocity(breathing)
    assert res.status == "ok"
    assert abs(res.velocity) <= speed_tolerance(res)
    assert abs(res.velocity) < 1e-3
    frozen = 0.5 + prof + 0.1 * rng.standard_normal((T, H))
    res = wave_velocity(frozen, center="space")
    assert res.status == "ok"
    assert abs(res.velocity) <= speed_tolerance(res)
    assert abs(res.velocity) < 1e-3
    assert wave_velocity(frozen).status == "weak"


def test_flat_input_is_labelled_not_an_error():
    res = wave_velocity(np.full((100, 50), 0.85))
    assert res.status == "flat" and np.isnan(res.velocity) and res.lags.size == 0
    assert ridge_coherence(np.full((100, 50), 0.85), lag=10) == 0.0


def test_open_column_speed_and_range():
    """A hopper-like open band (rows 50-149 of a ring, bumps 37 rows apart entering and leaving):
    speeds are recovered; at +1 row per step the ridge reaches max_shift = H // 2 = 50 at lag 50
    and the status says so ("range") while the lags before are still fitted."""
    centres = tuple(np.arange(5.0, 200.0, 37.0))
    for c in (-0.2, 0.5):
        rho = bumps(c, centres=centres, amps=(1.0,) * len(centres))[:, 50:150]
        res = wave_velocity(rho, periodic=False)
        assert res.status == "ok"
        assert abs(res.velocity - c) <= speed_tolerance(res)
    rho = bumps(1.0, centres=centres, amps=(1.0,) * len(centres))[:, 50:150]
    res = wave_velocity(rho, periodic=False)
    assert res.status == "range" and res.lags[-1] < 50
    assert abs(res.velocity - 1.0) <= speed_tolerance(res)


def test_spacetime_correlation_definition():
    """r(0, 0) = 1; |r| <= 1; a rigidly shifting pattern has r = 1 on its ridge; on an open
    column the normalisation over the overlap still gives 1 there."""
    rng = np.random.default_rng(3)
    base = rng.standard_normal(H)
    rho = np.array([np.roll(base, 2 * t) for t in range(300)])
    st = spacetime_correlation(rho, max_lag=10)
    assert st.r.shape == (11, H) and st.shifts[0] == -(H // 2)
    assert st.r[0, st.shifts == 0][0] == pytest.approx(1.0)
    assert np.all(np.abs(st.r) <= 1.0)
    for tau in (1, 5, 10):
        assert st.r[tau, st.shifts == (2 * tau + H // 2) % H - H // 2][0] == pytest.approx(1.0)
    # an open column sliding over a longer random profile
    long = rng.standard_normal(400)
    rho = np.array([long[200 - t : 300 - t] for t in range(150)])  # moves down 1 row per step
    st = spacetime_correlation(rho, max_lag=20, periodic=False)
    assert st.r[20, st.shifts == 20][0] == pytest.approx(1.0, abs=0.02)  # 0.02: means removed
    assert abs(st.r[20, st.shifts == 0][0]) < 0.2


# --------------------------------------------------------------------------------------------
# ridge coherence


def ar_field(c, phi, T=T, H=H, ell=4.0, seed=0):
    """A smooth random profile (Gaussian correlation length ``ell`` rows) carried at ``c`` rows
    per step whose shape forgets itself: g(t + 1) = phi g(t) + sqrt(1 - phi^2) xi(t), so the
    correlation along the ridge at lag L is phi^L exactly in expectation."""
    rng = np.random.default_rng(seed)
    k = 2 * np.pi * np.fft.rfftfreq(H)
    filt = np.exp(-0.5 * (k * ell) ** 2)
    xi = np.fft.rfft(rng.standard_normal((T, H)), axis=1) * filt
    g = np.empty_like(xi)
    g[0] = xi[0]
    for t in range(1, T):
        g[t] = phi * g[t - 1] + np.sqrt(1 - phi**2) * xi[t]
    t = np.arange(T)[:, None]
    return np.fft.irfft(g * np.exp(-1j * k * c * t), n=H, axis=1)


def test_coherence_of_noise_is_zero():
    """White noise: R is a correlation of N = (T - lag) H independent pairs, so its standard
    deviation is 1 / sqrt(N) (0.0018 here); 5 of them bound it."""
    z = np.random.default_rng(4).standard_normal((T, H))
    bound = 5 / np.sqrt((T - 500) * H)
    for velocity in (None, -0.2, 0.37):
        assert abs(ridge_coherence(z, lag=500, velocity=velocity)) < bound


@pytest.mark.parametrize("c", [-0.2, 0.373, 1.0])
def test_coherence_of_a_persisting_wave_is_one(c):
    """Noiseless bumps carried unchanged give R = 1 (a Fourier shift by c * 500 rows, 186.5 for
    c = 0.373, is exact to < 1e-3 for bumps 3 rows wide). With white noise of variance s2 added,
    R = S / (S + s2) where S is the pattern's mean-square fluctuation; its sampling error is of
    order 1 / sqrt((T - lag) H) = 0.002, bound at 5 of them. The ridge peak at lag 1 has the same
    noise cap, so R / peaks[0] is 1 within the same error."""
    assert ridge_coherence(bumps(c, noise=0.0), lag=500, velocity=c) > 0.999
    clean = bumps(c, noise=0.0)
    d = clean - clean.mean(axis=0) - clean.mean(axis=1, keepdims=True) + clean.mean()
    S = np.mean(d**2)
    expected = S / (S + 0.1**2)
    noisy = bumps(c, noise=0.1)
    r = ridge_coherence(noisy, lag=500)  # speed estimated from the data
    tol = 5 / np.sqrt((T - 500) * H)
    assert abs(r - expected) < tol
    assert abs(r / wave_velocity(noisy).peaks[0] - 1.0) < 2 * tol
    assert 0.7 < expected < 0.9  # the noise matters: the check above has teeth
    # open column: the same wave seen through rows 50-149, lag 60 (shift stays inside). Without
    # the step means (which change as crests enter and leave) R is 1 up to the linear
    # interpolation of a sub-cell shift (< 1e-3 for these bumps); with them a little less.
    band = bumps(c, noise=0.0)[:, 50:150]
    assert ridge_coherence(band, lag=60, velocity=c, periodic=False, center="time") > 0.999
    assert 0.95 < ridge_coherence(band, lag=60, velocity=c, periodic=False) < 1.0


def test_coherence_of_a_decaying_pattern_is_intermediate():
    """The forgetting field of ``ar_field`` with phi^100 = 1/2: R(lag 100) = 0.5 in expectation.
    One run has few independent samples (the shape lives ~145 steps, spans ~4 rows), so four
    seeds are averaged and the mean must lie within 4 standard errors (from their spread) of
    0.5; the standard error must itself be small (< 0.05) for the check to mean anything."""
    L = 100
    phi = 0.5 ** (1 / L)
    vals = np.array(
        [ridge_coherence(ar_field(-0.2, phi, seed=s), lag=L, velocity=-0.2) for s in range(4)]
    )
    se = vals.std(ddof=1) / np.sqrt(vals.size)
    assert se < 0.05
    assert abs(vals.mean() - 0.5) < 4 * se
    # and the coherence falls with the lag as phi^L: at lag 300, 1/8
    r300 = np.mean(
        [ridge_coherence(ar_field(-0.2, phi, seed=s), lag=300, velocity=-0.2) for s in range(4)]
    )
    assert r300 < 0.3


def test_coherence_rejects_bad_lag():
    with pytest.raises(ValueError, match="lag"):
        ridge_coherence(bumps(0.1, T=100), lag=100)


# --------------------------------------------------------------------------------------------
# shocks


def mask_rho(segments_per_step, T_, H_=H, low=0.3, high=0.95):
    """Two-level density: ``high`` on the given row ranges (mod H) at each step."""
    rho = np.full((T_, H_), low)
    for t in range(T_):
        for a, b in segments_per_step(t):
            rho[t, np.arange(a, b) % H_] = high
    return rho


def test_count_shocks_on_constructed_segments():
    """Three segments, one wrapping over the seam (rows 195-204 = 195..199, 0..4): 3 on a ring,
    4 on an open column (the wrapped one is cut in two there)."""
    rho = mask_rho(lambda t: [(30, 45), (100, 120), (195, 205)], 5)
    assert count_shocks(rho, threshold=0.6).tolist() == [3] * 5
    assert count_shocks(rho, threshold=0.6, periodic=False).tolist() == [4] * 5
    assert count_shocks(rho).tolist() == [3] * 5  # default threshold mean + 0.5 std = 0.54
    # width filter: a 2-row segment is not a shock at min_width = 3, is at 2
    rho = mask_rho(lambda t: [(30, 45), (100, 102)], 1)
    assert count_shocks(rho, threshold=0.6).tolist() == [1]
    assert count_shocks(rho, threshold=0.6, min_width=2).tolist() == [2]
    # a 1-row gap is bridged at max_gap = 1, not at 0; a 2-row gap never at max_gap = 1
    rho = mask_rho(lambda t: [(30, 45), (46, 60), (100, 110), (112, 120)], 1)
    assert count_shocks(rho, threshold=0.6).tolist() == [3]
    assert count_shocks(rho, threshold=0.6, max_gap=0).tolist() == [4]
    # isolated dense rows one apart (noise) are dropped before gaps are bridged, so they do not
    # add up to a segment
    rho = mask_rho(lambda t: [(30, 45), (100, 101), (102, 103), (104, 105)], 1)
    assert count_shocks(rho, threshold=0.6).tolist() == [1]
    # open column: a gap at the end is not bridged (rows 1-2 stay a 2-row, dropped, run)
    rho = mask_rho(lambda t: [(1, 3), (50, 60)], 1)
    assert count_shocks(rho, threshold=0.6, periodic=False).tolist() == [1]
    assert count_shocks(rho, threshold=0.6, periodic=False, min_width=2).tolist() == [2]
    # all dense ring = one segment; all dilute = none
    assert count_shocks(np.vstack([np.ones(H), np.zeros(H)]), threshold=0.5).tolist() == [1, 0]


def test_count_shocks_follows_merging():
    """Two segments approach, the gap between them shrinking by one row per step from 20 rows:
    2 while the gap is wider than max_gap, 1 from then on. Then the same across the seam: one
    segment over rows 190-199 and 0-3, the other starting 10 rows below and closing in."""
    steps = 30

    def segs(t):
        gap = max(20 - t, 0)
        return [(60, 80), (80 + gap, 100 + gap)]

    rho = mask_rho(segs, steps)
    counts = count_shocks(rho, threshold=0.6)
    gaps = np.maximum(20 - np.arange(steps), 0)
    assert counts.tolist() == np.where(gaps > 1, 2, 1).tolist()
    assert count_shocks(rho, threshold=0.6, max_gap=0).tolist() == np.where(gaps > 0, 2, 1).tolist()
    trend = shock_trend(counts, fraction=0.1)
    assert (trend.early, trend.late, trend.change, trend.n) == (2.0, 1.0, -1.0, 3)

    def seam(t):
        gap = max(10 - t, 0)
        return [(190, 204), (204 + gap, 220 + gap)]

    counts = count_shocks(mask_rho(seam, 15), threshold=0.6, max_gap=0)
    assert counts.tolist() == np.where(np.maximum(10 - np.arange(15), 0) > 0, 2, 1).tolist()


def test_count_shocks_with_binomial_noise():
    """Pipe-like rows of 10 cells: densities Binomial(10, p) / 10 with p = 0.95 in three shocks
    (one across the seam) and 0.5 elsewhere. Smoothed over 3 rows, the dilute rows have a
    standard deviation of 0.158 / sqrt(3) = 0.09 against a default threshold near 0.77, about 3
    of them: a spurious segment needs 3 consecutive such rows and occurs in of order 1 % of the
    steps (measured 0.6 %; 3.7 % without smoothing). We require 3 shocks in at least 97 % of
    1000 steps."""
    rng = np.random.default_rng(5)
    p = np.full(H, 0.5)
    for a, b in [(20, 40), (90, 115), (190, 210)]:
        p[np.arange(a, b) % H] = 0.95
    rho = rng.binomial(10, np.broadcast_to(p, (1000, H))) / 10
    counts = count_shocks(rho, smooth=3)
    assert np.mean(counts == 3) >= 0.97
    assert np.median(count_shocks(rho)) == 3


# --------------------------------------------------------------------------------------------
# per-run confidence intervals


def test_velocity_ci_degenerate_cases_are_labelled():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nothing may warn
        one = velocity_ci([-0.21])
        equal = velocity_ci([0.5, 0.5, 0.5, 0.5])
        empty = velocity_ci([])
        omit = velocity_ci([np.nan, -0.2, -0.2], nan_policy="omit")
    assert isinstance(one, RunCI)
    assert one == RunCI(-0.21, -0.21, -0.21, 1, "single")
    assert equal == RunCI(0.5, 0.5, 0.5, 4, "degenerate")
    assert empty.n == 0 and empty.method == "empty" and np.isnan(empty.estimate)
    assert omit == RunCI(-0.2, -0.2, -0.2, 2, "degenerate")
    with pytest.raises(ValueError, match="NaN"):
        velocity_ci([np.nan, 1.0])


def test_velocity_ci_of_spread_values():
    """30 values from N(-0.2, 0.05): the 95 % CI of the mean has half-width about 1.96 times the
    bootstrap's standard error, the sample's sd x sqrt((n - 1) / n) / sqrt(n) (the bootstrap
    resamples the sample); its Monte Carlo error with 2000 resamples is 2-3 %, so +-8 % holds a
    95 % interval and refuses a 90 % one (0.84 of the half-width). It contains the estimate, and
    the same seed gives the same interval."""
    v = np.random.default_rng(9).normal(-0.2, 0.05, 30)
    ci = velocity_ci(v, seed=1)
    assert ci.method == "bootstrap-bca" and ci.n == 30
    assert ci.low < ci.estimate < ci.high
    assert ci.estimate == pytest.approx(v.mean())
    half = 1.96 * v.std(ddof=0) / np.sqrt(30)
    assert (ci.high - ci.low) / 2 == pytest.approx(half, rel=0.08)
    assert velocity_ci(v, seed=1) == ci


def test_front_position_and_speed_of_a_climbing_packing_edge():
    """A packing (occupancy 1 above its edge, a noisy dilute 0.2 below) whose edge climbs at
    0.2 rows per step: the fitted speed is -0.2 within a tolerance of the one-row
    quantisation over the fitted span (1 row / 400 steps), r2 near 1; a fixed edge gives 0."""
    rng = np.random.default_rng(4)
    T, H, dt = 120, 200, 5
    t = np.arange(T) * dt
    edge = np.clip(180 - 0.2 * t, 0, None).astype(int)
    occ = np.where(np.arange(H)[None, :] <= edge[:, None], 1.0, 0.2)
    occ = np.clip(occ + rng.normal(0, 0.05, occ.shape), 0, 1)
    pos = front_position(occ, below=190)
    assert np.abs(pos - edge).max() <= 2
    fit = front_speed(pos, dt=dt, window=(40, 170))
    assert fit.status == "ok" and abs(fit.speed + 0.2) < 1 / 400 + 0.005 and fit.r2 > 0.99
    still = front_speed(front_position(np.tile(occ[:1], (T, 1))), dt=dt, window=(40, 190))
    assert abs(still.speed) < 1e-9
    assert front_speed(pos[:3], dt=dt).status == "too-few"


# ---- flux along the pipe (lga.analysis.flux) ------------------------------------------------

from lga.analysis.flux import vertical_flux  # noqa: E402


def pipe_grid(H=6, W=4):
    """Empty byte grid of a pipe: walls (bit 7) in the outer columns."""
    cells = np.zeros((H, W), dtype=np.uint8)
    cells[:, 0] = cells[:, -1] = 0x80
    return cells


@pytest.mark.parametrize(
    "row, col, channel, crossings",
    [
        (2, 1, 4, 1),  # down from (1, 1)
        (2, 2, 1, -1),  # up from (3, 2)
        (0, 1, 4, 1),  # down across the periodic seam, from row H - 1
        (2, 2, 3, 1),  # down-right into an even column: from (1, 1), one row down
        (2, 2, 2, 0),  # up-right into an even column: from (2, 1), same row index
        (2, 1, 5, 0),  # down-left into an odd column: from (2, 2), same row index
        (2, 1, 3, 0),  # down-right into column 1: its source is the wall, so it was reflected
        (2, 2, 6, 0),  # up-left into column 2 (W - 2): source is the right wall, reflected
        (2, 1, 0, 0),  # a rest particle does not move
    ],
)
def test_vertical_flux_counts_one_particle(row, col, channel, crossings):
    cells = pipe_grid()
    cells[row, col] |= 1 << channel
    assert vertical_flux(cells) == pytest.approx(crossings / cells.shape[0])


def test_vertical_flux_down_left_into_an_even_column():
    cells = pipe_grid(W=5)
    cells[2, 2] |= 1 << 5  # from the odd column 3, one row up
    assert vertical_flux(cells) == pytest.approx(1 / 6)


def test_vertical_flux_source_locked_or_solid_does_not_count():
    cells = pipe_grid()
    cells[2, 1] |= 1 << 4
    cells[1, 1] |= 0x80  # the source is locked (solid in the snapshot): a bounce-back
    assert vertical_flux(cells) == 0.0


def test_vertical_flux_free_fall_and_batch_shape():
    # every fluid cell falling: each of the 2 fluid cells of a row crosses the row below
    cells = pipe_grid()
    cells[:, 1:3] |= 1 << 4
    up = pipe_grid()
    up[:, 1:3] |= 1 << 1
    J = vertical_flux(np.stack([cells, up, pipe_grid()]))
    assert J.shape == (3,)
    np.testing.assert_allclose(J, [2.0, -2.0, 0.0])


def test_vertical_flux_open_column_and_bad_input():
    cells = pipe_grid()
    cells[0, 1] |= 1 << 4  # source off the grid (row -1) on an open column: not a move
    assert vertical_flux(cells, periodic=False) == 0.0
    with pytest.raises(ValueError, match="uint8"):
        vertical_flux(cells.astype(np.int64))


def test_vertical_flux_matches_row_counts_of_a_simulation():
    """Continuity, exactly: the per-boundary crossings of the step ending at each snapshot
    change the row counts by exactly the recorded amount (a 20 x 6 pipe, 40 steps)."""
    from lga.model.lattice import neighbour_offset, opposite
    from lga.options import RunOptions
    from lga.sim import run_scene

    res = run_scene(
        "pipe",
        {"density": 0.5, "H": 20, "W": 6},
        RunOptions(steps=40, seeds=[0], spacetime=True, snapshot_every=1),
    )
    out = res.output
    H, W = 20, 6
    for t in range(1, 41):
        x = out.snaps[0, t]
        into = np.zeros(H)  # net crossings downward into row r from row r - 1
        for c in range(W):
            for d in range(1, 7):
                dr, dc = neighbour_offset(opposite(d), c)
                if not 0 <= c + dc < W:
                    continue
                for r in range(H):
                    if (x[r, c] >> d) & 1 and not (x[(r + dr) % H, c + dc] >> 7) & 1:
                        if dr == -1:
                            into[r] += 1
                        elif dr == 1:
                            into[(r + 1) % H] -= 1
        np.testing.assert_array_equal(out.rows[0, t] - out.rows[0, t - 1], into - np.roll(into, -1))
        assert vertical_flux(x) == pytest.approx(into.sum() / H)
