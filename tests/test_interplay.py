"""Jamming and density waves in one container (lga.analysis.interplay), on synthetic data with known
answers."""

import warnings

import numpy as np
import pytest
from scipy import stats
from scipy.special import expit

from lga.analysis import interplay as ip


def test_flowing_intervals_from_clog_records():
    # clogs whose last exits are 99 and 499, restarts at 320 and 700, run of 1000 steps
    iv = ip.flowing_intervals([99, 499], [320, 700], 1000)
    assert iv == [(0, 100, True), (320, 500, True), (700, 1000, False)]
    # a clog that never restarts ends the run's flow
    assert ip.flowing_intervals([99], [-1], 1000) == [(0, 100, True)]
    # a failed pulse: the second record has the same last exit and no flow; flow resumes at 900
    assert ip.flowing_intervals([99, 99, 950], [-1, 900, 980], 1000) == [
        (0, 100, True),
        (900, 951, True),
        (980, 1000, False),
    ]
    assert ip.flowing_intervals([], [], 50) == [(0, 50, False)]
    with pytest.raises(ValueError):
        ip.flowing_intervals([1, 2], [3], 10)


def test_trailing_mean_and_event_windows():
    x = np.arange(10.0)
    m = ip.trailing_mean(x, 3)
    assert np.all(np.isnan(m[:2]))
    assert np.allclose(m[2:], np.convolve(x, np.ones(3) / 3, mode="valid"))
    w = ip.event_windows(x, [5, 1, 9], 3)  # the event at 1 has too little history
    assert w.tolist() == [[2, 3, 4], [6, 7, 8]]
    assert ip.event_windows(x, [1], 3).shape == (0, 3)


def test_random_flowing_times_respect_history():
    rng = np.random.default_rng(0)
    iv = [(0, 100, True), (300, 320, True), (500, 1000, False)]
    t = ip.random_flowing_times(iv, 50, 20_000, rng)
    inside = ((t >= 50) & (t < 100)) | ((t >= 550) & (t < 1000))
    assert inside.all()  # the 20-step stretch is too short for a 50-step history
    # uniform over the 50 + 450 allowed steps: 10 % in the first stretch; the binomial s.d. of
    # the fraction is 0.0021 for 20,000 draws, so 0.1 +- 0.01 is about 5 s.d.
    assert np.mean(t < 100) == pytest.approx(0.1, abs=0.01)


def test_triggered_test_in_batches_is_the_test_of_all_resamples_at_once():
    """Batching the resamples (PERMUTATION_BATCH) leaves scipy's permutations and their order,
    so the p-value is that of one batch of every resample, exactly (sizes of the workflow's
    points: 16 and 300 clogs against 800 and 4800 random times)."""
    rng = np.random.default_rng(4)
    for n_a, n_b in ((16, 800), (300, 4800)):
        a, b = rng.normal(0.1, 1, n_a), rng.normal(0, 1, n_b)
        whole = stats.permutation_test(
            (a, b),
            lambda u, v, axis: np.mean(u, axis=axis) - np.mean(v, axis=axis),
            vectorized=True,
            n_resamples=9999,
            alternative="two-sided",
            random_state=np.random.default_rng(7),
        )
        res = ip.triggered_test(a, b, n_resamples=9999, seed=7)
        assert ip.PERMUTATION_BATCH < 9999
        assert res.pvalue == whole.pvalue and res.difference == whole.statistic


def test_triggered_test_detects_a_shift_and_not_its_absence():
    rng = np.random.default_rng(1)
    a = rng.normal(1.0, 1.0, 200)
    b = rng.normal(0.0, 1.0, 400)
    res = ip.triggered_test(a, b, n_resamples=1999, seed=0)
    # a 1 s.d. shift with 200 and 400 values is z ~ 11: no permutation reaches it, so the
    # two-sided p-value is its floor, 2 / (resamples + 1)
    assert res.pvalue == pytest.approx(2 / 2000)
    assert res.difference == pytest.approx(a.mean() - b.mean())
    same = ip.triggered_test(rng.normal(size=200), rng.normal(size=400), n_resamples=1999)
    assert same.pvalue > 0.05  # one fixed draw of equal distributions (seeded)
    assert np.isnan(ip.triggered_test([1.0], b).pvalue)


def test_state_hazard_counts_exposure_and_clog_state():
    state = np.zeros(100, dtype=bool)
    state[40:60] = True
    iv = [(0, 50, True), (55, 80, True), (90, 100, False)]
    k_on, t_on, k_off, t_off = ip.state_hazard(state, iv)
    assert (t_on, t_off) == (10 + 5, 40 + 20 + 10)
    assert (k_on, k_off) == (1, 1)  # the first clog at step 49 (on), the second at 79 (off)


def test_hazard_ratio_recovers_a_known_ratio():
    # 30 runs, rates 0.01 (dense) and 0.002 (calm): true ratio 5
    rng = np.random.default_rng(2)
    t_on = rng.integers(2000, 4000, 30)
    t_off = rng.integers(8000, 12000, 30)
    k_on = rng.poisson(0.01 * t_on)
    k_off = rng.poisson(0.002 * t_off)
    hr = ip.hazard_ratio(k_on, t_on, k_off, t_off, n_resamples=999, seed=0)
    assert hr.exact_low < 5 < hr.exact_high
    assert hr.low < 5 < hr.high
    # ~900 and ~600 clogs: the ratio's relative s.e. is about sqrt(1/900 + 1/600) = 5 %
    assert hr.ratio == pytest.approx(5, rel=0.15)
    assert hr.exact_high / hr.exact_low < 1.5
    none = ip.hazard_ratio([0, 0, 0], [10, 10, 10], [0, 0, 0], [10, 10, 10])
    assert np.isnan(none.ratio) and np.isnan(none.exact_low)


def test_hazard_ratio_where_bca_fails_warns_nothing():
    """The clogs of a point of the workflow's interplay_p sweep (6 runs; all calm clogs in one
    run): BCa's jackknife meets infinite ratios (a third of the resamples have no calm clog),
    and nothing of it reaches the log of the table job (it warned four times per point)."""
    k_on, t_on = [13, 28, 28, 25, 0, 0], [6841, 6081, 6086, 5732, 7494, 7495]
    k_off, t_off = [0, 0, 0, 10, 0, 0], [20541, 18274, 18277, 17215, 22506, 22505]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        hr = ip.hazard_ratio(k_on, t_on, k_off, t_off, n_resamples=2000, seed=0)
    assert caught == []
    assert 0 < hr.exact_low < hr.ratio < hr.exact_high
    # a resample leaves out run 4, the only one with calm clogs, with probability (5/6)**6 =
    # 0.33, far above the 2.5 % of the upper side: the ratio is unbounded above (inf, not NaN),
    # while the lower side is a finite ratio below the estimate
    assert hr.high == np.inf
    assert 0 < hr.low < hr.ratio


def test_hazard_ratio_resamples_without_clogs_widen_the_interval():
    """8 runs with one dense and one calm clog in different runs: a resample holds no clog at
    all with probability (6/8)**8 = 0.10, more than either tail's 2.5 %. Such a resample has no
    ratio; the interval counts it as 0 on its lower side and as inf on its upper side, so it is
    [0, inf], never NaN. With the same clogs in every run every resample has the ratio 3, and
    the interval is finite."""
    t = [100] * 8
    hr = ip.hazard_ratio([1, 0, 0, 0, 0, 0, 0, 0], t, [0, 0, 0, 1, 0, 0, 0, 0], [300] * 8,
                         n_resamples=2000, seed=1)  # fmt: skip
    assert hr.ratio == pytest.approx(3.0)
    assert (hr.low, hr.high) == (0.0, np.inf)
    full = ip.hazard_ratio([5] * 8, t, [5] * 8, [300] * 8, n_resamples=2000, seed=1)
    assert full.ratio == pytest.approx(3.0)
    assert 0 < full.low <= 3.0 <= full.high < np.inf  # equal counts: every resample gives 3


def test_poisson_rate_ci_known_values():
    # Garwood: k = 0 gives [0, 3.689 / T]; k = 10 gives [4.795, 18.39] / T
    r, lo, hi = ip.poisson_rate_ci(0, 100)
    assert r == 0 and lo == 0 and hi == pytest.approx(0.03689, rel=1e-3)
    r, lo, hi = ip.poisson_rate_ci(10, 100)
    assert (lo, hi) == pytest.approx((0.04795, 0.1839), rel=1e-3)


def test_compaction_front_speed_of_a_growing_packing():
    # a packing (density 4) grows up from row 199 at 0.05 rows per step over a column at 1
    T, H = 200, 200
    rho = np.ones((T, H))
    for t in range(T):
        h = 5 + int(0.05 * t)
        rho[t, H - h :] = 4.0
    f = ip.compaction_front(rho, 0, T, H - 1, threshold=2.0, smooth=1)
    assert f.status == "ok"
    assert f.speed == pytest.approx(-0.05, abs=0.002)  # the staircase of int() costs < 1 row
    assert f.height[0] == 5 and f.height.max() == 14
    flat = ip.compaction_front(np.ones((50, 20)), 0, 50, 19, threshold=2.0)
    assert flat.status == "too-few"


def test_band_waves_measure_an_upward_wave_on_flowing_stretches():
    # crests 40 rows apart moving up at 0.1 rows per step, plus noise, in a column of 300 rows
    rng = np.random.default_rng(3)
    T, H = 6000, 300
    t = np.arange(T)[:, None]
    y = np.arange(H)[None, :]
    rho = 1.0 + 0.2 * np.sin(2 * np.pi * (y + 0.1 * t) / 40) + 0.05 * rng.normal(size=(T, H))
    iv = [(0, 2500, True), (2600, 2700, True), (3000, 6000, False)]  # the short one is skipped
    (w,) = ip.band_waves(rho, [(100, 200)], iv)
    assert w["steps"] == 2500 + 3000
    assert w["velocity"] == pytest.approx(-0.1, abs=0.005)
    # block means over 20 steps (2 rows of travel) keep sinc(0.05) of the amplitude 0.2 / sqrt 2
    assert w["amplitude"] == pytest.approx(0.2 / np.sqrt(2) * np.sinc(0.05), rel=0.05)
    assert w["coherence"] > 0.9
    (none,) = ip.band_waves(rho, [(100, 200)], [(0, 100, True)])
    assert none["steps"] == 0 and np.isnan(none["velocity"])


def _logistic_runs(rng, dens, runs, prob):
    d = np.repeat(dens, runs)
    return d, rng.random(d.size) < np.repeat(prob, runs)


def test_logistic_gof_statistics_by_hand():
    from scipy import special

    from lga.analysis.transition import fit_logistic

    dens = np.array([0.2, 0.3, 0.4, 0.5, 0.6])
    k = np.array([0, 1, 3, 4, 6])
    d = np.repeat(dens, 6)
    y = np.concatenate([np.arange(6) < j for j in k])
    gof = ip.logistic_gof(d, y, n_resamples=200, seed=1)
    fit = fit_logistic(d, y)
    prob = special.expit((dens - fit.rho_c) / fit.width)
    dev = 2 * np.sum(
        special.xlogy(k, k / (6 * prob)) + special.xlogy(6 - k, (6 - k) / (6 - 6 * prob))
    )
    pearson = np.sum((k - 6 * prob) ** 2 / (6 * prob * (1 - prob)))
    assert gof.status == "ok" and gof.dof == 3 and 0 < gof.n_resamples <= 200  # finite refits
    assert np.isclose(gof.deviance, dev, rtol=1e-12) and np.isclose(
        gof.pearson, pearson, rtol=1e-12
    )
    assert 1 / 201 <= gof.p_value <= 1
    # separated outcomes: the fit has no finite maximum and there is nothing to test
    sep = ip.logistic_gof(d, d > 0.35)
    assert sep.status == "separated" and np.isnan(sep.p_value)


def test_logistic_gof_is_calibrated_under_the_model():
    # 40 data sets of 8 runs per fill (fills 0.2-0.8 in steps of 0.025, as the rho_c sweeps)
    # drawn from a logistic (rho_c 0.45, w 0.03): the bootstrap p-value is then uniform, so the
    # number below 0.05 is Binomial(40, 0.05) (at most 6: its 98.6 % point) and their mean is
    # 0.5 with a standard deviation of 0.29 / sqrt(40) = 0.046 (0.5 +- 0.2: 4 sd). The
    # chi-square tail of the deviance ignores how sparse the counts are: it is near 1 for
    # almost every data set (mean 0.98 when written), so it cannot reject anything here.
    rng = np.random.default_rng(1)
    dens = np.arange(0.2, 0.81, 0.025)
    p_boot, p_chi2 = [], []
    for i in range(40):
        d, y = _logistic_runs(rng, dens, 8, expit((dens - 0.45) / 0.03))
        gof = ip.logistic_gof(d, y, n_resamples=300, seed=i)
        if gof.status == "ok":
            p_boot.append(gof.p_value)
            p_chi2.append(gof.p_deviance_chi2)
    assert len(p_boot) >= 30
    assert np.sum(np.array(p_boot) < 0.05) <= 6
    assert abs(np.mean(p_boot) - 0.5) < 0.2
    assert np.mean(p_chi2) > 0.8


def test_logistic_gof_rejects_a_plateau():
    rng = np.random.default_rng(3)
    dens = np.arange(0.2, 0.81, 0.025)
    # a jam probability that rises to a plateau of 0.5 instead of 1: with 20 runs per fill the
    # deviance is far out in the tail (the fitted curve overshoots at every high fill)
    d, y = _logistic_runs(rng, dens, 20, np.where(dens < 0.45, 0.02, 0.5))
    bad = ip.logistic_gof(d, y, n_resamples=1000, seed=0)
    assert bad.status == "ok" and bad.p_value < 0.01


def test_logistic_gof_bootstrap_matches_chi2_with_many_runs():
    # with 400 runs per fill the deviance is chi-square(dof) under the model, so the bootstrap
    # p-value agrees with the chi-square tail up to its Monte-Carlo error (sd <= 0.5 / sqrt(1000)
    # = 0.016; the bound 0.08 is 5 sd)
    rng = np.random.default_rng(5)
    dens = np.linspace(0.3, 0.6, 7)
    d, y = _logistic_runs(rng, dens, 400, expit((dens - 0.45) / 0.05))
    gof = ip.logistic_gof(d, y, n_resamples=1000, seed=2)
    assert gof.status == "ok"
    assert abs(gof.p_value - gof.p_deviance_chi2) < 0.08
    assert abs(gof.p_deviance_chi2 - gof.p_pearson_chi2) < 0.08
