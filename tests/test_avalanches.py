"""Avalanche records with censoring, the renewal mean, the size distribution and the size laws
(lga.analysis.avalanches), on synthetic data with known answers."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy import optimize, stats

from lga.analysis.avalanches import (
    LawFit,
    SizeLawComparison,
    TailFit,
    avalanche_records,
    censored_mean_size,
    compare_size_laws,
    fit_avalanche_tail,
    fit_size_laws,
    mean_size,
    scaled_size_histograms,
)
from lga.analysis.stats import CI

Z95 = stats.norm.ppf(0.975)
WIDTHS = np.arange(2.0, 11.0)  # outlet widths 2, 3, ..., 10


def table(rows):
    return pd.DataFrame(
        rows, columns=["seed", "index", "size", "last_exit_step", "break_step", "restart_step"]
    )


def test_avalanche_records_by_hand():
    av = table(
        [
            # seed 0: fresh fill (dropped), a flowing avalanche, a failed pulse, another, then flow
            (0, 0, 100, 50, 250, 255),
            (0, 1, 30, 400, 600, -1),  # restarted at 255, last exit 400: 146 flowing steps
            (0, 2, 0, 599, 800, 805),  # the pulse at 600 restarted nothing: size 0, dropped
            (0, 3, 20, 900, 1100, 1102),  # flowing from 805 to 900: 96 steps
            # seed 1: only the fresh fill clogged, then flowing to the end
            (1, 0, 80, 70, 270, 275),
        ]
    )
    rec = avalanche_records(av, {0: 100 + 30 + 20 + 7, 1: 80 + 500, 2: 900}, steps=2000)
    assert rec.attrs == {"failed_pulses": 1, "runs_without_clog": 1}
    got = [tuple(r) for r in rec.itertuples(index=False)]
    assert got == [
        (0, 1, 30, 146, True),
        (0, 3, 20, 96, True),
        (0, -1, 7, 2000 - 1102 + 1, False),  # still flowing: censored
        (1, -1, 500, 2000 - 275 + 1, False),
    ]
    with pytest.raises(ValueError, match="exits"):
        avalanche_records(av, {0: 10}, steps=2000)


def test_censored_mean_size_removes_the_truncation_bias():
    # runs of 3000 particles, avalanches geometric with mean 1000 (a clog per particle with
    # probability 1/1000): the completed avalanches alone are biased low (long ones do not fit
    # in a run), the renewal estimate (all particles / clogs) is not. 1000 runs: the estimate's
    # relative s.e. is about 1/sqrt(3000 clogs) = 1.8 %, so 4 s.e. = 7 %.
    rng = np.random.default_rng(3)
    sizes, flags = [], []
    for _ in range(1000):
        left = 3000
        while True:
            s = int(rng.geometric(1 / 1000))
            if s > left:
                sizes.append(left)
                flags.append(False)
                break
            sizes.append(s)
            flags.append(True)
            left -= s
    sizes, flags = np.array(sizes), np.array(flags)
    ci = censored_mean_size(sizes, flags, n_resamples=300)
    assert abs(ci.estimate - 1000) < 70
    assert ci.low < 1000 < ci.high
    naive = sizes[flags].mean()
    assert naive < 800  # the bias the censoring removes
    assert np.isnan(censored_mean_size([5, 6], [False, False]).estimate)


def law_data(n, a=1.0, c=0.05, rel=0.02, seed=0):
    rng = np.random.default_rng(seed)
    D = np.arange(2.0, 11.0)
    m = np.exp(a + c * D**n) * (1 + rel * rng.standard_normal(D.size))
    return D, m, rel * m


def test_fit_size_laws_recovers_n_two():
    # relative errors of 2 %: sigma of ln <s> = 0.02; the profile interval of n contains 2
    # (a 95 % interval: this seed does), n = 2 passes its goodness of fit and the LR test,
    # n = 1 is rejected by both (its misfit in ln <s> is of order 1 against 0.02)
    D, m, se = law_data(2.0)
    laws = {f.law: f for f in fit_size_laws(D, m, se)}
    free, two, one = laws["power-n"], laws["power-2"], laws["power-1"]
    assert free.params["n"].low < 2.0 < free.params["n"].high
    assert abs(free.params["n"].estimate - 2.0) < 0.1
    assert free.dof == 6 and two.dof == 7
    assert not two.rejected and two.lr_pvalue > 0.05
    assert one.rejected and one.lr_pvalue < 1e-6
    assert two.chi2 >= free.chi2 - 1e-9
    assert laws["divergence"].law == "divergence"


def test_fit_size_laws_rejects_n_two_for_other_exponents():
    D, m, se = law_data(1.2, c=0.4)
    laws = {f.law: f for f in fit_size_laws(D, m, se)}
    assert abs(laws["power-n"].params["n"].estimate - 1.2) < 0.15
    assert not laws["power-n"].rejected
    assert laws["power-2"].rejected and laws["power-2"].lr_pvalue < 1e-6
    with pytest.raises(ValueError):
        fit_size_laws(D[:3], m[:3], se[:3])


# ---------------------------------------------------------------------------------------------
# the size distribution (moved with the functions from lga.analysis.clogging)


def test_fit_avalanche_tail_recovers_discrete_rate():
    # s = 5 + Geometric(p) - 1 (support 5, 6, ...), p = 1 - e^-0.5: rate 0.5. 1500 tail sizes:
    # se(rate) = p / sqrt(n (1 - p)) = 0.013. Sizes below s_min (from another law) are ignored.
    # The continuous MLE 1 / mean(s - s_min) = e^0.5 - 1 = 0.65 on these data is > 10 s.e. off,
    # so the test tells the discrete law from the continuous one.
    rng = np.random.default_rng(21)
    p = 1 - math.exp(-0.5)
    tail = 5 + rng.geometric(p, 1500) - 1
    sizes = np.concatenate([tail, rng.integers(0, 5, 700)])
    r = fit_avalanche_tail(sizes, s_min=5)
    assert isinstance(r, TailFit) and r.status == "ok" and r.method == "negative-binomial-exact"
    assert r.n_tail == 1500 and r.mean_excess == pytest.approx(tail.mean() - 5)
    assert abs(r.rate - 0.5) < 4 * p / math.sqrt(1500 * (1 - p))
    assert r.low < r.rate < r.high


def test_fit_avalanche_tail_coverage():
    # 200 repetitions of 100 sizes, discrete and continuous: coverage of the exact 95 %
    # intervals at least 0.95 - 3 binomial s.e. (0.905); for the continuous fit also at most
    # 0.95 + 3 s.e. (exact for continuous data).
    rng = np.random.default_rng(5)
    p = 1 - math.exp(-0.2)
    hits_d = hits_c = 0
    for _ in range(200):
        rd = fit_avalanche_tail(3 + rng.geometric(p, 100) - 1, s_min=3)
        hits_d += rd.low <= 0.2 <= rd.high
        rc = fit_avalanche_tail(2.0 + rng.exponential(5.0, 100), s_min=2.0, discrete=False)
        assert rc.method == "chi-square-exact"
        hits_c += rc.low <= 0.2 <= rc.high
    se = math.sqrt(0.95 * 0.05 / 200)
    assert hits_d / 200 >= 0.95 - 3 * se
    assert 0.95 - 3 * se <= hits_c / 200 <= 0.95 + 3 * se


def test_fit_avalanche_tail_degenerate_and_errors():
    r = fit_avalanche_tail([4, 4, 4, 4, 2], s_min=4)
    assert r.status == "all-at-s-min" and r.high == math.inf
    assert r.rate == r.low == pytest.approx(-math.log1p(-(0.025 ** (1 / 4))))
    with pytest.raises(ValueError, match="s_min"):
        fit_avalanche_tail([1, 2, 3], s_min=10)
    with pytest.raises(ValueError, match="whole"):
        fit_avalanche_tail([1.5, 2, 3])
    with pytest.raises(ValueError, match=">= 0"):
        fit_avalanche_tail([-1, 2, 3])


def test_mean_size_ci():
    # 400 geometric sizes with mean 20 (sd sqrt(380) = 19.5): s.e. 0.97; BCa interval width
    # ~2 z s.e. within 20 % (bootstrap noise at 2000 resamples is a few %).
    rng = np.random.default_rng(13)
    s = rng.geometric(0.05, 400)
    ci = mean_size(s, seed=1)
    assert isinstance(ci, CI) and ci.method == "bootstrap-bca"
    se = math.sqrt(380 / 400)
    assert abs(ci.estimate - 20) < 4 * se
    assert abs((ci.high - ci.low) / (2 * Z95 * s.std(ddof=1) / math.sqrt(400)) - 1) < 0.2


def test_scaled_size_histograms_collapse():
    # Geometric sizes with means 20 and 80: s / <s> is close to a unit exponential for both, so
    # on common bins the two histograms agree within 4 combined Poisson s.e. (unscaled sizes
    # would differ by a factor ~4). Each also matches its exact expectation, the geometric
    # probability of ceil(a <s>) <= s < ceil(b <s>) per bin [a, b), within 4 s.e. plus 2 % (the
    # sample mean's own error, 1.6 % at n = 4000, moves the bin edges).
    rng = np.random.default_rng(17)
    probs = {3: 0.05, 6: 0.0125}
    groups = {g: rng.geometric(p, 4000) for g, p in probs.items()}
    h = scaled_size_histograms(groups, bins=np.linspace(0, 4, 9))
    assert list(h.columns) == [
        "group",
        "bin_low",
        "bin_high",
        "x",
        "count",
        "density",
        "density_se",
        "n",
        "mean_size",
    ]
    a, b = (h[h.group == g].reset_index(drop=True) for g in (3, 6))
    assert a.mean_size[0] == pytest.approx(groups[3].mean())
    ok = (a["count"] >= 10) & (b["count"] >= 10)
    assert ok.sum() >= 6
    diff = (a.density - b.density)[ok].abs()
    assert np.all(diff < 4 * np.hypot(a.density_se, b.density_se)[ok])
    for g, t in ((3, a), (6, b)):
        m, q = groups[g].mean(), 1 - probs[g]
        j_lo, j_hi = (np.maximum(np.ceil(e * m), 1) for e in (t.bin_low, t.bin_high))
        tail = q ** (j_lo - 1) - q ** (j_hi - 1)  # P(s >= j) = q^(j - 1) for j >= 1
        expected = tail / (t.bin_high - t.bin_low)
        assert np.all(np.abs(t.density - expected)[ok] < 4 * t.density_se[ok] + 0.02 * expected[ok])
    # default bins cover every size: the histogram integrates to 1
    full = scaled_size_histograms(groups, bins=25)
    for _, g in full.groupby("group"):
        assert np.sum(g.density * (g.bin_high - g.bin_low)) == pytest.approx(1.0)


def test_scaled_size_histograms_dataframe_input_and_zero_mean():
    df = pd.DataFrame({"D": [3, 3, 3, 5, 5], "size": [1, 2, 3, 0, 0]})
    h = scaled_size_histograms(df, bins=4, by="D")
    assert set(h.group) == {3, 5}
    assert h[h.group == 5]["count"].sum() == 0 and (h[h.group == 5].mean_size == 0).all()
    assert not h.isna().any().any()
    with pytest.raises(ValueError, match="by="):
        scaled_size_histograms(df)


# ---------------------------------------------------------------------------------------------
# <s> against D


def exp_law_means(a=1.0, c=0.05):
    return np.exp(a + c * WIDTHS**2)


def divergence_means(A=100.0, d_c=11.0, gamma=1.0):
    return A * (d_c - WIDTHS) ** -gamma


def test_compare_size_laws_exact_data():
    # noiseless data are reproduced exactly by their own law
    m = exp_law_means()
    r = compare_size_laws(WIDTHS, m, 0.03 * m)
    assert isinstance(r, SizeLawComparison) and isinstance(r.exp_law, LawFit)
    assert r.exp_law.chi2 < 1e-18
    assert r.exp_law.params["a"].estimate == pytest.approx(1.0)
    assert r.exp_law.params["c"].estimate == pytest.approx(0.05)
    m = divergence_means()
    d = compare_size_laws(WIDTHS, m, 0.03 * m).divergence
    assert d.status == "ok" and d.chi2 < 1e-10
    assert d.params["D_c"].estimate == pytest.approx(11.0, rel=1e-6)
    assert d.params["gamma"].estimate == pytest.approx(1.0, rel=1e-5)
    assert d.params["A"].estimate == pytest.approx(100.0, rel=1e-5)


def test_compare_size_laws_prefers_exp_d2_for_exp_d2_data():
    # 9 widths, 3 % errors. Noiseless, the divergence law misfits exp(0.05 D^2) by chi2 ~ 42
    # (15 at 5 %, scaling as 1 / error^2), so delta AIC ~ 40 with s.d. ~ 2 sqrt(42) ~ 13:
    # delta AIC > 0 holds with margin > 3 s.d. The parameters are within 4 Wald s.e.
    m = exp_law_means()
    assert compare_size_laws(WIDTHS, m, 0.03 * m).delta_aic > 30  # the noiseless margin
    rng = np.random.default_rng(31)
    mm = m * np.exp(0.03 * rng.standard_normal(m.size))
    r = compare_size_laws(WIDTHS, mm, 0.03 * mm)
    assert r.preferred == "exp-d2" and r.delta_aic > 0
    assert r.delta_aic == pytest.approx(r.divergence.aic - r.exp_law.aic)
    assert r.exp_law.aic == pytest.approx(r.exp_law.chi2 + 4)
    assert r.divergence.aic == pytest.approx(r.divergence.chi2 + 6)
    # the Wald s.e. the tolerance is built from, checked against (X' W X)^-1 of the linear
    # model computed here, so that a wide reported interval cannot loosen the check
    X = np.column_stack([np.ones(WIDTHS.size), WIDTHS**2])
    cov = np.linalg.inv(X.T @ X / 0.03**2)
    for i, (name, truth) in enumerate((("a", 1.0), ("c", 0.05))):
        ci = r.exp_law.params[name]
        se = (ci.high - ci.low) / (2 * Z95)
        assert se == pytest.approx(np.sqrt(cov[i, i]), rel=1e-9)
        assert abs(ci.estimate - truth) < 4 * se


def test_compare_size_laws_prefers_divergence_for_divergence_data():
    # <s> = 100 (11 - D)^-1 with 5 % errors: exp(c D^2) misfits by chi2 ~ 34 noiseless
    # (delta AIC ~ -32, s.d. ~ 12 over noise). D_c lies in its profile interval (a 95 % interval;
    # checked on this seed) and within two half-widths of it (~4 s.e.) of the truth.
    m = divergence_means()
    rng = np.random.default_rng(8)
    mm = m * np.exp(0.05 * rng.standard_normal(m.size))
    r = compare_size_laws(WIDTHS, mm, 0.05 * mm)
    assert r.preferred == "divergence" and r.delta_aic < 0
    dc = r.divergence.params["D_c"]
    assert dc.method == "profile"
    assert dc.low <= 11.0 <= dc.high and abs(dc.estimate - 11.0) < dc.high - dc.low
    assert dc.low > WIDTHS.max()
    g = r.divergence.params["gamma"]
    se = (g.high - g.low) / (2 * Z95)
    # the s.e. of gamma against a three-parameter least-squares fit of the same law in ln <s>
    # (scipy.optimize.curve_fit, absolute sigma 0.05): the same Jacobian, found independently
    _, cov = optimize.curve_fit(
        lambda x, lna, gamma, d_c: lna - gamma * np.log(d_c - x),
        WIDTHS,
        np.log(mm),
        p0=(np.log(100.0), 1.0, 11.0),
        sigma=np.full(WIDTHS.size, 0.05),
        absolute_sigma=True,
    )
    assert se == pytest.approx(np.sqrt(cov[1, 1]), rel=1e-3)
    assert abs(g.estimate - 1.0) < 4 * se


def test_compare_size_laws_open_profile_and_errors():
    # data that grow like exp(0.3 D): D_c runs off to infinity, the profile interval is open
    m = np.exp(0.3 * WIDTHS)
    d = compare_size_laws(WIDTHS, m, 0.05 * m).divergence
    assert d.params["D_c"].high == math.inf and d.params["D_c"].method.startswith("profile-open")
    assert np.isfinite(d.params["D_c"].estimate)
    with pytest.raises(ValueError, match="at least 4 distinct widths"):
        compare_size_laws([2, 3, 4], [1, 2, 3], [0.1, 0.1, 0.1])
    with pytest.raises(ValueError, match="> 0"):
        compare_size_laws([2, 3, 4, 5], [1, 2, 3, 4], [0.1, 0, 0.1, 0.1])
