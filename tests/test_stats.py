"""Tests for lga.analysis.stats: confidence intervals, logistic jamming fit, flow peak.

Stochastic checks use fixed seeds, so each test is deterministic; the tolerances are chosen from
the sampling error of the quantity checked (stated next to each), so a correct implementation
passes with margin while a biased or mis-scaled one fails.
"""

import functools
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import optimize, special, stats

from lga.analysis.stats import (
    CI,
    binomial_ci,
    mean_ci,
    peak_flow_density,
    point_stats,
    proportion_ci,
)
from lga.analysis.transition import LogisticFit, critical_density, fit_logistic, logistic_gof

REPO = Path(__file__).resolve().parents[1]
GRID = np.round(np.linspace(0.05, 1.0, 20), 10)  # 20 densities 0.05, 0.10, ..., 1.00


def logistic_summary(runs, rho_c=0.2, w=0.02, seed=0, grid=GRID):
    """Synthetic sweep: `runs` runs per density, jammed with P = expit((rho - rho_c) / w)."""
    rng = np.random.default_rng(seed)
    density = np.repeat(grid, runs)
    jammed = rng.random(density.size) < special.expit((density - rho_c) / w)
    seeds = np.tile(np.arange(runs), grid.size)
    return pd.DataFrame({"density": density, "seed": seeds, "jammed": jammed})


def fisher_se(grid, runs, rho_c, w):
    """Standard errors of (rho_c, w) from the inverse expected Fisher information.

    With eta = (rho - rho_c) / w, I = sum_i n p_i (1 - p_i) g_i g_i^T, where
    g_i = d eta_i / d(rho_c, w) = (-1 / w, -(rho_i - rho_c) / w^2).
    """
    p = special.expit((grid - rho_c) / w)
    g = np.stack([-np.ones_like(grid) / w, -(grid - rho_c) / w**2])
    info = (runs * p * (1 - p) * g) @ g.T
    return np.sqrt(np.diag(np.linalg.inv(info)))


def minimize_oracle(z, n, k):
    """Maximum-likelihood (b0, b1) of logit P = b0 + b1 z by scipy.optimize.minimize.

    An independent solver (trust-region with the exact Hessian) to check the package's damped
    Newton fit against. Returns (b0, b1) and whether scipy reports success.
    """
    n = np.asarray(n, dtype=float)
    k = np.asarray(k, dtype=float)

    def fun(b):
        eta = b[0] + b[1] * z
        return float(np.sum(n * np.logaddexp(0.0, eta) - k * eta))

    def jac(b):
        r = n * special.expit(b[0] + b[1] * z) - k
        return np.array([r.sum(), (r * z).sum()])

    def hess(b):
        p = special.expit(b[0] + b[1] * z)
        w = n * p * (1.0 - p)
        h01 = (w * z).sum()
        return np.array([[w.sum(), h01], [h01, (w * z * z).sum()]])

    frac = np.clip(k.sum() / n.sum(), 1e-6, 1 - 1e-6)
    x0 = np.array([np.log(frac / (1 - frac)), 0.0])
    res = optimize.minimize(
        fun, x0, jac=jac, hess=hess, method="trust-exact", options={"gtol": 1e-10}
    )
    return res.x, bool(res.success)


@functools.cache
def wilson_oracle(k, n, confidence=0.95):
    """scipy's Wilson score interval (cached: binomtest costs ~1 ms a call)."""
    ci = stats.binomtest(int(k), int(n)).proportion_ci(confidence, method="wilson")
    return ci.low, ci.high


def exact_coverage(p, n, confidence=0.95):
    """P(the Wilson interval covers p) for k ~ Binomial(n, p), from the pmf and scipy's interval."""
    ks = np.arange(n + 1)
    bounds = np.array([wilson_oracle(int(k), n, confidence) for k in ks])
    covers = (bounds[:, 0] <= p) & (p <= bounds[:, 1])
    return float(np.sum(stats.binom.pmf(ks, n, p) * covers))


def check_fit(fit):
    assert isinstance(fit, LogisticFit)
    for v in (fit.rho_c, fit.width, fit.low, fit.high):
        assert np.isfinite(v)
    assert fit.low <= fit.rho_c <= fit.high
    assert fit.width >= 0


# ---------------------------------------------------------------------------------------------
# mean_ci


def test_mean_ci_coverage_normal():
    # 400 samples of n=30 from N(1, 2^2). A bootstrap 95 % interval at n=30 covers ~0.93-0.95
    # (it is slightly narrow for small n). Binomial SE of the coverage over 400 repetitions is
    # sqrt(0.94 * 0.06 / 400) ~ 0.012, so [0.90, 0.99] is about 3 SE either side.
    rng = np.random.default_rng(12345)
    hits = 0
    reps = 400
    for i in range(reps):
        ci = mean_ci(rng.normal(1.0, 2.0, size=30), n_resamples=500, seed=i)
        assert ci.method == "bootstrap-bca"
        assert ci.low <= ci.estimate <= ci.high
        hits += ci.low <= 1.0 <= ci.high
    assert 0.90 <= hits / reps <= 0.99


def test_mean_ci_width_matches_standard_error():
    # For n=400 the interval half-width should be ~1.96 s / sqrt(n); the bootstrap estimate
    # of it has a few percent Monte Carlo error with 2000 resamples, so allow 15 %.
    x = np.random.default_rng(7).exponential(1.0, size=400)
    ci = mean_ci(x)
    expected = 1.96 * x.std(ddof=1) / np.sqrt(x.size)
    assert (ci.high - ci.low) / 2 == pytest.approx(expected, rel=0.15)
    assert ci.estimate == pytest.approx(x.mean())


def test_mean_ci_degenerate_and_single_no_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ci = mean_ci([0.1] * 12)
        single = mean_ci([3.5])
        pair = mean_ci([1.0, 2.0])
    assert ci == CI(0.1, 0.1, 0.1, "degenerate")
    assert single == CI(3.5, 3.5, 3.5, "single")
    assert pair.method.startswith("bootstrap")
    assert 1.0 <= pair.low <= 1.5 <= pair.high <= 2.0


def test_mean_ci_bca_fallback_is_finite():
    # 29 zeros and a one: nearly degenerate; whatever method is used the result must be finite
    # and contain the estimate.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ci = mean_ci([0.0] * 29 + [1.0], n_resamples=200)
    assert ci.method in ("bootstrap-bca", "bootstrap-percentile")
    assert np.isfinite([ci.low, ci.high]).all()
    assert ci.low <= ci.estimate <= ci.high


@pytest.mark.parametrize("bad", [[], [1.0, np.nan], [np.inf]])
def test_mean_ci_rejects_bad_input(bad):
    with pytest.raises(ValueError, match="values"):
        mean_ci(bad)


# ---------------------------------------------------------------------------------------------
# proportion_ci


def test_wilson_matches_scipy():
    # The package's vectorised Wilson formula against scipy's, for every k at n = 1..40 (95 %)
    # and at a few n for two other confidence levels.
    from lga.analysis.stats import _wilson

    cases = [(0.95, n) for n in range(1, 41)] + [(c, n) for c in (0.9, 0.99) for n in (1, 2, 7, 30)]
    for confidence, n in cases:
        ks = np.arange(n + 1)
        low, high = _wilson(ks, np.full_like(ks, n), confidence)
        ref = np.array([wilson_oracle(int(k), n, confidence) for k in ks])
        np.testing.assert_allclose(low, ref[:, 0], rtol=0, atol=1e-15)
        np.testing.assert_allclose(high, ref[:, 1], rtol=0, atol=1e-15)
        for k in (0, n // 3, n):
            ci = binomial_ci(k, n, confidence)
            assert ci.method == "wilson" and ci.estimate == k / n
            assert (ci.low, ci.high) == pytest.approx(tuple(ref[k]), abs=1e-15)


def test_proportion_ci_quoted_intervals():
    # The numbers of the issue: 1 and 29 jams in 30 runs (a percentile bootstrap gave [0, 0.10]
    # and [0.90, 1.00]).
    one = proportion_ci([True] + [False] * 29)
    assert one.method == "wilson" and one.estimate == 1 / 30
    assert (one.low, one.high) == pytest.approx((0.00591, 0.16670), abs=1e-5)
    most = proportion_ci([True] * 29 + [False])
    assert most.method == "wilson" and most.estimate == 29 / 30
    assert (most.low, most.high) == pytest.approx((0.83330, 0.99409), abs=1e-5)


@pytest.mark.parametrize("n", [1, 2, 10, 30])
@pytest.mark.parametrize("value", [True, False])
def test_proportion_ci_identical_outcomes(n, value):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ci = proportion_ci([value] * n)
    low, high = wilson_oracle(n if value else 0, n)
    assert ci.method == "wilson"
    assert ci.estimate == (1.0 if value else 0.0)
    assert (ci.low, ci.high) == pytest.approx((low, high), abs=1e-15)
    assert (ci.high == 1.0) if value else (ci.low == 0.0)
    assert 0.0 <= ci.low <= ci.estimate <= ci.high <= 1.0
    assert ci.high - ci.low > 0  # never a zero-width interval for a proportion


def test_binomial_ci_degenerate_counts():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        none = binomial_ci(0, 0)
        one_yes, one_no = binomial_ci(1, 1), binomial_ci(0, 1)
    assert none == CI(0.5, 0.0, 1.0, "no-data")
    # n = 1: [1 / (1 + z^2), 1] and its mirror image, z = 1.96
    z2 = stats.norm.ppf(0.975) ** 2
    assert one_yes == CI(1.0, pytest.approx(1 / (1 + z2)), 1.0, "wilson")
    assert one_no == CI(0.0, 0.0, pytest.approx(z2 / (1 + z2)), "wilson")
    assert binomial_ci(np.int64(3), np.int64(10)) == binomial_ci(3.0, 10.0)
    for k, n in ((3, 2), (-1, 2), (1, -1), (1.5, 3), (1, np.nan), ("a", 3)):
        with pytest.raises(ValueError, match="k"):
            binomial_ci(k, n)


def test_jam_interval_coverage_by_simulation():
    # 2000 synthetic sweeps of 30 runs at each of four true jam probabilities, through
    # point_stats. The number of sweeps whose interval covers the truth is Binomial(2000, C),
    # C = the exact coverage at that p (from the binomial pmf and scipy's Wilson interval), so
    # the estimate has SE sqrt(C (1 - C) / 2000) ~ 0.004-0.005; a correct implementation is
    # within 4 SE with probability > 0.9999 per p, an interval one outcome too narrow or too wide
    # at common k (or a normal-approximation interval) is not.
    #
    # The exact coverage is not 93-97 % at every p: Wilson's coverage oscillates with p because
    # k is discrete. At n = 30 it is 94.0 % (p = 0.03), 97.4 % (0.1 and 0.9: above the band, on
    # the safe side) and 95.7 % (0.5); its minimum over [0.05, 0.95] is 92.1 % (p ~ 0.12). The
    # average over p is the near-nominal property (next test).
    truths = np.array([0.03, 0.1, 0.5, 0.9])
    sweeps, runs = 2000, 30
    rng = np.random.default_rng(20240611)
    jammed = rng.random((sweeps, truths.size, runs)) < truths[None, :, None]
    df = pd.DataFrame(
        {
            "sweep": np.repeat(np.arange(sweeps), truths.size * runs),
            "density": np.tile(np.repeat(truths, runs), sweeps),
            "jammed": jammed.ravel(),
        }
    )
    out = point_stats(df, by=["sweep", "density"])
    assert set(out["jam_method"]) == {"wilson"} and (out["n_runs"] == runs).all()
    covered = (out["jam_low"] <= out["density"]) & (out["density"] <= out["jam_high"])
    measured = covered.groupby(out["density"]).mean()
    exact = {p: exact_coverage(p, runs) for p in truths}
    for p in truths:
        se = np.sqrt(exact[p] * (1 - exact[p]) / sweeps)
        assert abs(measured[p] - exact[p]) <= 4 * se, (p, measured[p], exact[p])
    assert exact[0.03] == pytest.approx(0.940, abs=5e-4)
    assert exact[0.5] == pytest.approx(0.957, abs=5e-4)
    assert exact[0.1] == pytest.approx(0.974, abs=5e-4)
    assert exact[0.9] == pytest.approx(exact[0.1], abs=1e-12)  # the interval is symmetric
    assert min(exact.values()) >= 0.93  # no under-coverage at these p


def test_jam_interval_average_coverage():
    # Averaged over the true p the Wilson interval is near-nominal. 2000 synthetic sweeps with
    # 30 runs each, p drawn uniformly from [0.05, 0.95] per sweep; the covered count is
    # Binomial(2000, average coverage), SE sqrt(0.95 * 0.05 / 2000) ~ 0.0049, so the 4-SE band
    # around the nominal 0.95 is [0.9305, 0.9695], i.e. 93-97 %. The exact average (a fine p
    # grid, pmf times indicator) is 95.3 %; the exact Clopper-Pearson interval averages 97.2 %
    # (conservative) and a percentile bootstrap of the 0/1 mean 93.3 %.
    sweeps, runs = 2000, 30
    rng = np.random.default_rng(77)
    truth = rng.uniform(0.05, 0.95, sweeps)
    jammed = rng.random((sweeps, runs)) < truth[:, None]
    df = pd.DataFrame({"sweep": np.repeat(np.arange(sweeps), runs), "jammed": jammed.ravel()})
    out = point_stats(df, by="sweep")
    measured = np.mean((out["jam_low"] <= truth) & (truth <= out["jam_high"]))
    se = np.sqrt(0.95 * 0.05 / sweeps)
    assert abs(measured - 0.95) <= 4 * se, measured
    grid = np.linspace(0.05, 0.95, 181)
    average = np.mean([exact_coverage(p, runs) for p in grid])
    assert average == pytest.approx(0.953, abs=0.002)


def test_proportion_ci_accepts_zero_one_and_rejects_other():
    assert proportion_ci([0, 1, 1, 0]).estimate == 0.5
    with pytest.raises(ValueError, match="outcomes"):
        proportion_ci([0, 2])
    with pytest.raises(ValueError, match="empty"):
        proportion_ci([])


# ---------------------------------------------------------------------------------------------
# fit_logistic


def test_fit_logistic_recovers_parameters():
    # rho_c=0.2, w=0.02, 20 densities 0.05..1.0, 200 runs each. SEs from the inverse Fisher
    # information (asymptotically the MLE's SD): ~0.0022 for rho_c and ~0.0013 for w (400
    # simulated data sets gave SDs 0.0021 and 0.0013 and no detectable bias). A correct MLE is
    # within 4 SE with probability > 0.9999; a fit off by more than ~0.009 in rho_c fails.
    se_rho, se_w = fisher_se(GRID, 200, 0.2, 0.02)
    assert se_rho < 0.003 and se_w < 0.003  # the check is informative
    df = logistic_summary(200, seed=2024)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fit = fit_logistic(df["density"], df["jammed"])
    assert fit.status == "ok"
    assert abs(fit.rho_c - 0.2) < 4 * se_rho
    assert abs(fit.width - 0.02) < 4 * se_w
    assert fit.low == fit.high == fit.rho_c


def test_fit_logistic_separated():
    d = [0.1, 0.1, 0.2, 0.2, 0.3, 0.3, 0.4, 0.4]
    j = [0, 0, 0, 0, 1, 1, 1, 1]
    fit = fit_logistic(d, j)
    check_fit(fit)
    assert fit.status == "separated"
    assert (fit.low, fit.high) == (0.2, 0.3)
    assert fit.rho_c == pytest.approx(0.25)
    assert fit.width == pytest.approx(0.1)


def test_fit_logistic_overlap_at_one_density_is_not_separated():
    # Mixed outcomes only at 0.2: rho_c -> 0.2 (the limit of the MLE) while w -> 0; reported as
    # "quasi-separated" with the neighbouring densities as bracket.
    d = [0.1] * 4 + [0.2] * 4 + [0.3] * 4
    j = [0] * 4 + [0, 1, 0, 1] + [1] * 4
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fit = fit_logistic(d, j)
    check_fit(fit)
    assert fit.status == "quasi-separated"
    assert fit.rho_c == 0.2
    assert (fit.low, fit.high) == (0.1, 0.3)


def test_fit_logistic_overlap_at_two_densities_is_ok():
    d = [0.1] * 4 + [0.2] * 4 + [0.3] * 4 + [0.4] * 4
    j = [0] * 4 + [0, 0, 0, 1] + [0, 1, 1, 1] + [1] * 4
    fit = fit_logistic(d, j)
    check_fit(fit)
    assert fit.status == "ok"
    assert 0.2 < fit.rho_c < 0.3  # symmetric data: rho_c = 0.25
    assert fit.rho_c == pytest.approx(0.25, abs=1e-6)


@pytest.mark.parametrize(
    ("density", "jammed", "status", "bracket", "rho_c"),
    [
        ([0.3, 0.3, 0.5, 0.7], [1, 1, 1, 1], "all-jammed", (0.0, 0.3), 0.3),
        ([0.3, 0.5, 0.7, 0.7], [0, 0, 0, 0], "never-jammed", (0.7, 1.0), 0.7),
        ([0.4, 0.4, 0.4], [0, 1, 1], "single-density", (0.0, 1.0), 0.4),
        ([0.4, 0.4, 0.4], [1, 1, 1], "all-jammed", (0.0, 0.4), 0.4),
        ([0.1, 0.1, 0.2, 0.2], [1, 0, 0, 0], "no-trend", (0.0, 1.0), 0.15),
        # overlapping outcomes, jam probability falling (3/4, 2/4, 1/4): finite MLE, slope < 0
        (
            [0.1] * 4 + [0.2] * 4 + [0.3] * 4,
            [1, 1, 1, 0] + [1, 1, 0, 0] + [1, 0, 0, 0],
            "no-trend",
            (0.0, 1.0),
            0.2,
        ),  # fmt: skip
        ([0.1, 0.1, 0.2, 0.3], [0, 1, 1, 1], "quasi-separated", (0.0, 0.2), 0.1),
    ],
)
def test_fit_logistic_edge_cases(density, jammed, status, bracket, rho_c):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fit = fit_logistic(density, np.array(jammed, bool))
    check_fit(fit)
    assert fit.status == status
    assert (fit.low, fit.high) == pytest.approx(bracket)
    assert fit.rho_c == pytest.approx(rho_c)
    assert fit.width == pytest.approx(bracket[1] - bracket[0])


def test_fit_logistic_single_seed_per_density():
    df = logistic_summary(1, rho_c=0.4, w=0.1, seed=3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fit = fit_logistic(df["density"], df["jammed"])
    check_fit(fit)
    assert fit.status in ("ok", "separated", "quasi-separated")
    assert 0.05 <= fit.rho_c <= 1.0


def test_fit_logistic_rejects_bad_input():
    with pytest.raises(ValueError, match="length"):
        fit_logistic([0.1, 0.2], [True])
    with pytest.raises(ValueError, match="empty"):
        fit_logistic([], [])
    with pytest.raises(ValueError, match="density"):
        fit_logistic([0.1, np.nan], [True, False])


def test_newton_fit_agrees_with_scipy_oracle():
    # The package has one logistic solver, a vectorised damped Newton iteration, used for the fit
    # on all runs (fit_logistic) and for the bootstrap refits (_replicate_sets). Check it against
    # an independent scipy.optimize.minimize fit on random data sets, and the two call paths
    # against each other. The oracle stops at gradient ~1e-8 (gtol), Newton at rounding level,
    # so they agree to ~1e-6 relative in rho_c where the slope is small (rho_c ill-determined).
    from lga.analysis.transition import _MIN_SLOPE, _group, _replicate_sets, _standardise

    rng = np.random.default_rng(11)
    checked = {"ok": 0, "no-trend": 0}
    for _ in range(80):
        grid = np.sort(rng.choice(GRID, size=rng.integers(3, 10), replace=False))
        rho_c = rng.uniform(0.1, 0.9)
        w = 10 ** rng.uniform(-2, -0.5) * rng.choice([1, 1, 1, -1])  # some falling curves
        df = logistic_summary(int(rng.integers(2, 30)), rho_c, w, int(rng.integers(1e9)), grid)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            fit = fit_logistic(df["density"], df["jammed"])
        dens, _, n, k = _group(df["density"].to_numpy(), df["jammed"].to_numpy())
        status, rho, low, high = _replicate_sets(dens, n[None, :], k[None, :])
        assert (rho[0], low[0], high[0]) == pytest.approx(
            (fit.rho_c, fit.low, fit.high), rel=1e-12, abs=1e-12
        )
        if fit.status not in checked:
            continue
        c, s = _standardise(dens)
        (b0, b1), _ = minimize_oracle((dens - c) / s, n, k)
        if fit.status == "ok":
            assert b1 > _MIN_SLOPE
            assert fit.rho_c == pytest.approx(c - s * b0 / b1, rel=1e-6, abs=1e-7)
            assert fit.width == pytest.approx(s / b1, rel=1e-6)
        else:  # falling or flat: the oracle's slope is not positive (or runs off to -inf)
            assert b1 <= _MIN_SLOPE
        checked[fit.status] += 1
    assert checked["ok"] >= 20 and checked["no-trend"] >= 5


def test_newton_converges_on_every_fittable_replicate():
    # After _classify, every data set passed to the solver has a finite MLE; the damped Newton
    # iteration must converge on all of them (it needs <= 15 of its 100 iterations in practice),
    # including nearly separated data with a very steep slope.
    from lga.analysis.transition import _OK, _classify, _newton_batch, _standardise

    rng = np.random.default_rng(3)
    for _ in range(40):
        grid = np.sort(rng.choice(GRID, size=rng.integers(2, 20), replace=False))
        rho_c, w = rng.uniform(0.0, 1.1), 10 ** rng.uniform(-3.5, 0.5) * rng.choice([1, -1])
        n = rng.integers(0, int(rng.integers(1, 200)) + 1, size=(200, grid.size))
        k = rng.binomial(n, special.expit((grid - rho_c) / w))
        status, *_ = _classify(grid, n, k)
        fit = status == _OK
        c, s = _standardise(grid)
        _, _, done = _newton_batch((grid - c) / s, n[fit], k[fit], max_iter=30)
        assert done.all()
    steep_n = np.full((1, GRID.size), 10_000)
    steep_k = np.where(GRID > 0.5, 10_000, 0)[None, :]
    steep_k[0, 9] += 1  # one jam just below the step, one non-jam just above
    steep_k[0, 10] -= 1
    assert _classify(GRID, steep_n, steep_k)[0][0] == _OK
    c, s = _standardise(GRID)
    _, b1, done = _newton_batch((GRID - c) / s, steep_n, steep_k)
    assert done.all() and b1[0] > 100


# ---------------------------------------------------------------------------------------------
# critical_density


def test_critical_density_contains_truth_and_shrinks():
    # The 95 % interval contains rho_c=0.2; its width scales like 1/sqrt(runs), so going from 30
    # to 120 runs per density should roughly halve it. w=0.03 so that the transition spans a few
    # grid densities (with w much below the 0.05 grid spacing, 30 runs often give separated
    # data, whose interval is the grid bracket and does not shrink like 1/sqrt(runs)). Median
    # over 11 data sets each damps data-set-to-data-set variation; accept ratios in
    # [0.25, 0.75] around the expected 0.5. The percentile interval covers ~0.93 here (measured
    # over 800 simulated data sets), so require >= 8 of 11 hits (P(<= 7 hits) ~ 0.01).
    widths = {}
    for runs in (30, 120):
        w = []
        hits = 0
        for s in range(11):
            df = logistic_summary(runs, w=0.03, seed=100 + s)
            res = critical_density(df, n_resamples=400, seed=s)
            assert res["low"] <= res["rho_c"] <= res["high"]
            assert res["n_runs"] == runs * 20 and res["n_densities"] == 20
            hits += res["low"] <= 0.2 <= res["high"]
            w.append(res["high"] - res["low"])
        assert hits >= 8
        widths[runs] = np.median(w)
    assert 0.25 < widths[120] / widths[30] < 0.75


def test_critical_density_coverage():
    # 100 synthetic data sets (30 runs per density, w=0.03). The stratified percentile interval
    # covers ~0.93 here (measured over 800 data sets; percentile bootstraps run slightly narrow).
    # Binomial SE over 100 data sets ~0.025: require >= 85 hits (P < 0.005 at a true coverage
    # of 0.93); an interval ~30 % too narrow (coverage ~0.83) fails.
    hits = 0
    for s in range(100):
        df = logistic_summary(30, w=0.03, seed=5000 + s)
        res = critical_density(df, n_resamples=200, seed=s)
        hits += res["low"] <= 0.2 <= res["high"]
    assert hits >= 85


def test_critical_density_fields_and_types():
    res = critical_density(logistic_summary(30, seed=1), n_resamples=200)
    assert set(res) == {
        "rho_c",
        "low",
        "high",
        "width",
        "status",
        "method",
        "n_runs",
        "n_densities",
        "separated_fraction",
        "gof_deviance",
        "gof_df",
        "gof_p",
        "gof_n_replicates",
    }
    assert res["status"] == "ok"
    assert res["method"] == "stratified-bootstrap-percentile"
    assert 0.0 <= res["separated_fraction"] <= 1.0
    for key in ("rho_c", "low", "high", "width", "separated_fraction", "gof_deviance", "gof_p"):
        assert isinstance(res[key], float) and np.isfinite(res[key])
    assert 0.0 < res["gof_p"] <= 1.0 and res["gof_df"] == res["n_densities"] - 2


def test_critical_density_separated_uses_bracket():
    df = pd.DataFrame({"density": np.repeat([0.1, 0.2, 0.3, 0.4], 5)})
    df["jammed"] = df["density"] > 0.25
    res = critical_density(df, n_resamples=200)
    assert res["status"] == "separated"
    assert (res["low"], res["high"]) == (0.2, 0.3)
    assert res["rho_c"] == pytest.approx(0.25)
    assert res["method"] == "bracket"
    assert res["separated_fraction"] == 1.0


def test_critical_density_quasi_separated_not_zero_width():
    # Resampling keeps 0.2 mixed in (almost) every replicate, so a pure bootstrap would give a
    # zero-width interval at 0.2; the reported interval must span the neighbouring densities.
    df = pd.DataFrame({"density": np.repeat([0.1, 0.2, 0.3], 30)})
    df["jammed"] = (df["density"] > 0.2) | ((df["density"] == 0.2) & (np.arange(90) % 2 == 0))
    res = critical_density(df, n_resamples=200)
    assert res["status"] == "quasi-separated"
    assert res["low"] <= 0.1 and res["high"] >= 0.3


@pytest.mark.parametrize(
    ("value", "status", "bracket"),
    [(True, "all-jammed", (0.0, 0.1)), (False, "never-jammed", (0.4, 1.0))],
)
def test_critical_density_all_or_never(value, status, bracket):
    df = pd.DataFrame({"density": np.repeat([0.1, 0.2, 0.3, 0.4], 5), "jammed": value})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = critical_density(df, n_resamples=100)
    assert res["status"] == status
    assert (res["low"], res["high"]) == pytest.approx(bracket)
    assert res["low"] <= res["rho_c"] <= res["high"]


def test_critical_density_single_seed_per_density():
    df = logistic_summary(1, rho_c=0.4, w=0.1, seed=3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = critical_density(df, n_resamples=300)
    assert res["method"].endswith("case-bootstrap-percentile")
    assert all(np.isfinite(res[k]) for k in ("rho_c", "low", "high", "width"))
    assert res["low"] <= res["rho_c"] <= res["high"]
    assert res["high"] > res["low"]  # resampling runs across densities gives a real spread


def test_critical_density_single_density():
    df = pd.DataFrame({"density": 0.3, "jammed": [True, False, True, False]})
    res = critical_density(df, n_resamples=100)
    assert res["status"] == "single-density"
    assert res["low"] == 0.0 and res["high"] == 1.0


# ---------------------------------------------------------------------------------------------
# peak_flow_density


def triangular_flow(runs, seed=0, sd=0.05, flat_top=False):
    """Mean flow 0.5 * max(0, 1 - |rho - 0.2| / 0.2) plus N(0, sd^2) noise per run.

    With ``flat_top`` the mean is 0.5 at 0.15, 0.20 and 0.25 (a plateau instead of a peak).
    """
    rng = np.random.default_rng(seed)
    density = np.repeat(GRID, runs)
    mean = 0.5 * np.clip(1 - np.abs(density - 0.2) / 0.2, 0, None)
    if flat_top:
        mean[np.abs(density - 0.2) < 0.06] = 0.5
    return pd.DataFrame({"density": density, "flow_rate": mean + rng.normal(0, sd, density.size)})


def test_peak_flow_density_triangle():
    # Per-density mean SE = 0.05 / sqrt(30) ~ 0.009; the peak (0.5 at rho=0.2) beats its
    # neighbours (0.375) by ~14 SE, so the argmax is 0.2 in the data and in every replicate.
    res = peak_flow_density(triangular_flow(30, seed=4))
    assert res["rho_peak"] == pytest.approx(0.2)
    assert res["low"] <= 0.2 <= res["high"]
    assert res["high"] - res["low"] <= 0.1 + 1e-12
    se = 0.05 / np.sqrt(30)
    assert abs(res["flow_peak"] - 0.5) < 4 * se
    assert res["flow_low"] <= res["flow_peak"] <= res["flow_high"]
    # The percentile interval of the peak mean is about +-1.96 of the sample's own standard error
    # (the bootstrap resamples the data, so its width follows the sample's spread, not the true
    # sd); its Monte Carlo error with 1000 resamples is a few per cent. +-12 % keeps a 95 %
    # interval and refuses a 90 % one (0.84 of the width) or a 68 % one (0.51).
    peak = triangular_flow(30, seed=4).query("density == 0.2")["flow_rate"]
    se_hat = peak.std(ddof=1) / np.sqrt(peak.size)
    width = res["flow_high"] - res["flow_low"]
    assert width == pytest.approx(2 * 1.96 * se_hat, rel=0.12)
    assert res["method"] == "stratified-bootstrap-percentile"
    assert (res["n_runs"], res["n_densities"]) == (600, 20)


def test_peak_flow_density_flat_peak_widens_interval():
    # Equal mean flow at 0.15, 0.2, 0.25 (noise SE ~0.009 per mean): the argmax is uncertain
    # among them, so the interval must span more than one density.
    res = peak_flow_density(triangular_flow(30, seed=5, flat_top=True))
    assert 0.15 - 1e-12 <= res["rho_peak"] <= 0.25 + 1e-12
    assert res["high"] - res["low"] >= 0.05 - 1e-12
    assert 0.15 - 1e-12 <= res["low"] and res["high"] <= 0.25 + 1e-12


def test_peak_flow_density_single_seed():
    res = peak_flow_density(triangular_flow(1, seed=6, sd=0.01))
    assert res["method"] == "single-run-per-density"
    assert res["rho_peak"] == pytest.approx(0.2)
    assert res["low"] == res["high"] == res["rho_peak"]
    assert all(np.isfinite(v) for v in res.values() if isinstance(v, float))


# ---------------------------------------------------------------------------------------------
# point_stats


def sweep_table(runs=10, seed=0):
    df = logistic_summary(runs, rho_c=0.3, w=0.05, seed=seed)
    df["flow_rate"] = np.random.default_rng(seed + 1).poisson(3.0, len(df)) / 10.0
    return df


def test_point_stats_one_row_per_density_and_ordered_bounds():
    df = sweep_table().sample(frac=1.0, random_state=1)  # shuffled input
    out = point_stats(df, n_resamples=300)
    assert list(out["density"]) == sorted(df["density"].unique())
    assert (out["n_runs"] == 10).all()
    assert list(out.columns) == [
        "density",
        "n_runs",
        "flow_mean",
        "flow_low",
        "flow_high",
        "flow_method",
        "jam_prob",
        "jam_low",
        "jam_high",
        "jam_method",
    ]
    assert (out["flow_low"] <= out["flow_mean"]).all() and (
        out["flow_mean"] <= out["flow_high"]
    ).all()
    assert (out["jam_low"] <= out["jam_prob"]).all() and (out["jam_prob"] <= out["jam_high"]).all()
    means = df.groupby("density")["flow_rate"].mean().to_numpy()
    np.testing.assert_allclose(out["flow_mean"], means)
    assert set(out["jam_method"]) == {"wilson"}
    counts = df.groupby("density")["jammed"].agg(["sum", "size"])
    ref = np.array([wilson_oracle(int(k), int(n)) for k, n in counts.to_numpy()])
    np.testing.assert_allclose(out[["jam_low", "jam_high"]], ref, rtol=0, atol=1e-15)


def test_point_stats_missing_columns_and_grouping():
    df = sweep_table(runs=4)
    flow_only = point_stats(df.drop(columns="jammed"), n_resamples=100)
    assert "jam_prob" not in flow_only and "flow_mean" in flow_only
    jam_only = point_stats(df.drop(columns="flow_rate"), n_resamples=100)
    assert "flow_mean" not in jam_only and "jam_prob" in jam_only
    df["scene"] = np.where(df["seed"] % 2 == 0, "a", "b")
    two = point_stats(df, by=["scene", "density"], n_resamples=100)
    assert len(two) == 40 and (two["n_runs"] == 2).all()
    assert len(point_stats(df, by="scene", n_resamples=100)) == 2
    with pytest.raises(KeyError, match="nope"):
        point_stats(df, by="nope")


# ---------------------------------------------------------------------------------------------
# reproducibility and import hygiene


def test_same_seed_same_numbers():
    x = np.random.default_rng(0).normal(size=25)
    assert mean_ci(x, seed=3) == mean_ci(x, seed=3)
    assert mean_ci(x, seed=3) != mean_ci(x, seed=4)
    df = sweep_table(runs=10)
    assert critical_density(df, n_resamples=200, seed=5) == critical_density(
        df, n_resamples=200, seed=5
    )
    assert critical_density(df, n_resamples=200, seed=5) != critical_density(
        df, n_resamples=200, seed=6
    )
    flow = triangular_flow(10, seed=1, sd=0.3)
    assert peak_flow_density(flow, seed=2) == peak_flow_density(flow, seed=2)
    pd.testing.assert_frame_equal(
        point_stats(df, n_resamples=200, seed=1), point_stats(df, n_resamples=200, seed=1)
    )


def test_import_is_light():
    code = (
        "import sys, lga.analysis.stats; "
        "bad = [m for m in sys.modules if m.split('.')[0] == 'numba' "
        "or (m.startswith('lga.') and m not in ('lga.analysis', 'lga.analysis.stats'))]; "
        "print(bad); sys.exit(1 if bad else 0)"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


# ---------------------------------------------------------------------------------------------
# goodness of fit of the logistic jam curve


def _jam_table(rng, dens, runs, prob):
    d = np.repeat(dens, runs)
    return d, rng.random(d.size) < prob(d)


def test_logistic_gof_p_is_calibrated_under_a_logistic_truth():
    """Under the model, P(p <= 0.1) = 0.1: of 200 tables, the rejections are Binomial(200, 0.1)
    (mean 20, sd 4.2); 8-34 is +-3 sd. A p computed against the wrong null (e.g. the
    chi-square law where it does not hold) drifts out of it."""
    rng = np.random.default_rng(11)
    dens = np.round(np.arange(0.15, 0.31, 0.01), 2)
    truth = lambda x: special.expit((x - 0.23) / 0.02)  # noqa: E731
    ps = [logistic_gof(*_jam_table(rng, dens, 10, truth), 200, seed=i)["p"] for i in range(200)]
    rejected = int(np.sum(np.asarray(ps) <= 0.1))
    assert 8 <= rejected <= 34, rejected


def test_logistic_gof_rejects_a_curve_the_logistic_cannot_follow():
    """A jam probability that jumps from 0.05 to a plateau of 0.6 (not a logistic from 0 to 1):
    with 30 runs at each of 13 densities the fit is rejected (p at its floor 1/201)."""
    rng = np.random.default_rng(3)
    dens = np.round(np.arange(0.2, 0.81, 0.05), 2)
    g = logistic_gof(*_jam_table(rng, dens, 30, lambda x: np.where(x < 0.5, 0.05, 0.6)), 200)
    assert g["p"] < 0.01 and g["df"] == dens.size - 2 and g["n_replicates"] > 150
    s = critical_density(pd.DataFrame({"density": np.repeat(dens, 30), "jammed": False}))
    assert np.isnan(s["gof_p"])  # never jammed: no finite fit, no test
