"""Tests for lga.analysis.clogging: jam probability against width, time to clog, avalanche statistics.

Synthetic data with known answers and fixed seeds, so every test is deterministic. Each
stochastic tolerance is derived from the sampling error of the quantity checked (stated next
to it): a correct implementation passes with margin, a biased or mis-scaled one fails.
"""

import math
import warnings

import numpy as np
import pandas as pd
import pytest
from scipy import optimize, special, stats

from lga.analysis.clogging import (
    ClogTime,
    CriticalWidth,
    ExponentialGoF,
    Survival,
    clog_time,
    critical_width,
    exponential_gof,
    first_clog,
    kaplan_meier,
)

Z95 = stats.norm.ppf(0.975)
WIDTHS = np.arange(2.0, 11.0)  # outlet widths 2, 3, ..., 10


def jam_runs(runs, d_c=5.3, w=0.7, seed=0, widths=WIDTHS):
    """`runs` runs per width, jammed with P = expit((d_c - D) / w)."""
    rng = np.random.default_rng(seed)
    D = np.repeat(widths, runs)
    return D, rng.random(D.size) < special.expit((d_c - D) / w)


def fisher_se(widths, runs, d_c, w):
    """Standard errors of (d_c, w) from the inverse expected Fisher information.

    eta = (d_c - D) / w, I = sum n p (1 - p) g g^T with g = (1 / w, -(d_c - D) / w^2).
    """
    p = special.expit((d_c - widths) / w)
    g = np.stack([np.ones_like(widths) / w, -(d_c - widths) / w**2])
    return np.sqrt(np.diag(np.linalg.inv((runs * p * (1 - p) * g) @ g.T)))


def check_width(res):
    assert isinstance(res, CriticalWidth)
    for v in (res.d_c, res.low, res.high, res.width, res.d_upper, res.separated_fraction):
        assert np.isfinite(v)
    assert res.low <= res.d_c <= res.high


# ---------------------------------------------------------------------------------------------
# 1. critical width


def test_critical_width_recovers_logistic():
    # d_c = 5.3, w = 0.7, 9 widths x 150 runs: Fisher SEs ~0.06 (d_c) and ~0.05 (w). A correct
    # MLE is within 4 SE with probability > 0.9999; the percentile bootstrap interval has width
    # ~2 * 1.96 SE (a factor 0.7-1.4 allows for the bootstrap's own noise at 1000 replicates and
    # finite-sample skew); a mis-scaled reflection D -> x (wrong d_upper factor) fails both.
    se_dc, se_w = fisher_se(WIDTHS, 150, 5.3, 0.7)
    assert se_dc < 0.1 and se_w < 0.1
    D, y = jam_runs(150, seed=11)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = critical_width(D, y, n_resamples=1000, seed=1)
    check_width(res)
    assert res.status == "ok"
    assert res.method == "stratified-bootstrap-percentile"
    assert abs(res.d_c - 5.3) < 4 * se_dc
    assert abs(res.width - 0.7) < 4 * se_w
    assert 0.7 < (res.high - res.low) / (2 * Z95 * se_dc) < 1.4
    assert (res.n_runs, res.n_widths) == (D.size, WIDTHS.size)
    assert res.d_upper == 2 * D.max()


def test_critical_width_is_the_mle_in_width():
    # The fit runs along x = 1 - D / d_upper; the MLE must be the MLE of the logistic in D itself,
    # found here independently by minimising the negative log-likelihood in (d_c, log w).
    D, y = jam_runs(20, d_c=6.1, w=1.2, seed=5)

    def nll(theta):
        eta = (theta[0] - D) / math.exp(theta[1])
        return float(np.sum(np.logaddexp(0.0, eta) - y * eta))

    ref = optimize.minimize(
        nll,
        [D.mean(), 0.0],
        method="Nelder-Mead",
        options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 10000},
    )
    for d_upper in (None, 13.0, 50.0):  # the result does not depend on the cap
        res = critical_width(D, y, d_upper=d_upper, n_resamples=50)
        assert res.status == "ok"
        assert res.d_c == pytest.approx(ref.x[0], abs=1e-5)
        assert res.width == pytest.approx(math.exp(ref.x[1]), rel=1e-5)


@pytest.mark.parametrize(
    ("width", "jammed", "status", "bracket", "d_c"),
    [
        # last width that always jammed (4) to the first that never did (5)
        ([3, 3, 4, 4, 5, 5, 6, 6], [1, 1, 1, 1, 0, 0, 0, 0], "separated", (4.0, 5.0), 4.5),
        ([3, 3, 4, 4, 5, 5], [1, 1, 1, 1, 1, 1], "all-jammed", (5.0, 20.0), 5.0),
        ([3, 3, 4, 4, 5, 5], [0, 0, 0, 0, 0, 0], "never-jammed", (0.0, 3.0), 3.0),
        ([4, 4, 4], [0, 1, 1], "single-width", (0.0, 20.0), 4.0),
        ([3, 3, 4, 4, 5, 5], [1, 1, 0, 1, 0, 0], "quasi-separated", (3.0, 5.0), 4.0),
        ([3, 3, 4, 4, 5, 5], [0, 0, 1, 0, 1, 1], "no-trend", (0.0, 20.0), 4.0),
    ],
)
def test_critical_width_degenerate_brackets(width, jammed, status, bracket, d_c):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = critical_width(width, jammed, d_upper=20.0, n_resamples=200)
    check_width(res)
    assert res.status == status
    assert (res.low, res.high) == pytest.approx(bracket, abs=1e-9)
    assert res.d_c == pytest.approx(d_c, abs=1e-9)
    assert res.method.startswith("bracket")


def test_critical_width_default_cap_and_errors():
    res = critical_width([3, 3, 4, 4, 5, 5], [1] * 6)
    assert res.status == "all-jammed" and (res.low, res.high) == (5.0, 10.0)
    # one run per width: runs are resampled across widths, which can drop the widest one, so the
    # bracket is widened by the bootstrap (and says so)
    res = critical_width([3, 4, 5], [1, 1, 1])
    assert res.status == "all-jammed" and res.low < 5.0 and res.high == 10.0
    assert res.method == "bracket+case-bootstrap-percentile"
    with pytest.raises(ValueError, match="d_upper"):
        critical_width([3, 4, 5], [1, 0, 0], d_upper=4.0)
    with pytest.raises(ValueError, match="> 0"):
        critical_width([0, 4, 5], [1, 0, 0])
    with pytest.raises(ValueError, match="length"):
        critical_width([3, 4], [1])
    D, y = jam_runs(10, seed=3)
    assert critical_width(D, y, seed=7) == critical_width(D, y, seed=7)


# ---------------------------------------------------------------------------------------------
# 2. time to clog


def test_kaplan_meier_hand_example():
    # times 1, 2, 2+, 3, 4+, 5 (+ = never clogged): at risk 6, 5, 3, 1 at t = 1, 2, 3, 5
    km = kaplan_meier([1, 2, 2, 3, 4, 5], [1, 1, 0, 1, 0, 1])
    assert isinstance(km, Survival) and km.method == "kaplan-meier"
    assert km.time.tolist() == [1, 2, 3, 5]
    assert km.at_risk.tolist() == [6, 5, 3, 1]
    assert km.events.tolist() == [1, 1, 1, 1]
    assert km.survival == pytest.approx([5 / 6, 2 / 3, 4 / 9, 0.0])
    # Greenwood on the log(-log) scale at t = 1 and t = 3, by hand
    for j, (s, gw) in {0: (5 / 6, 1 / 30), 2: (4 / 9, 1 / 30 + 1 / 20 + 1 / 6)}.items():
        e = Z95 * math.sqrt(gw) / abs(math.log(s))
        assert km.low[j] == pytest.approx(s ** math.exp(e))
        assert km.high[j] == pytest.approx(s ** math.exp(-e))
    assert km.low[3] == 0.0 and km.high[3] == km.high[2]  # S = 0: [0, previous upper bound]
    assert (km.n_runs, km.n_censored) == (6, 2)


def test_kaplan_meier_without_censoring_is_empirical():
    rng = np.random.default_rng(4)
    t = np.ceil(rng.exponential(30.0, 50))
    km = kaplan_meier(t, np.ones(t.size, bool))
    assert km.method == "empirical"
    for j, u in enumerate(km.time):
        k = int(np.sum(t > u))
        assert km.survival[j] == pytest.approx(k / t.size)
        ci = stats.binomtest(k, t.size).proportion_ci(method="exact")
        assert (km.low[j], km.high[j]) == pytest.approx((ci.low, ci.high))


def test_kaplan_meier_follows_true_survival_with_censoring():
    # 2000 exponential runs (tau = 100) censored at random lengths, uniform on [0, 300]. At each
    # clog time before 200 KM is within 4 of its standard errors of exp(-t / tau) (the largest
    # deviation over the correlated points is ~2 s.e. here); the s.e. is taken from the interval,
    # (high - low) / (2 z), the Greenwood s.e. to first order. A KM that counted the censored
    # runs as clogs, or dropped them, is off by 12-14 s.e. at t ~ 100.
    rng = np.random.default_rng(8)
    x, c = rng.exponential(100.0, 2000), rng.uniform(0.0, 300.0, 2000)
    km = kaplan_meier(np.minimum(x, c), x < c)
    se = (km.high - km.low) / (2 * Z95)
    inner = km.time < 200  # leave out the tail, where few runs are at risk
    assert np.all(np.abs(km.survival - np.exp(-km.time / 100.0))[inner] < 4 * se[inner])


def test_kaplan_meier_no_events():
    km = kaplan_meier([10, 10, 10], [0, 0, 0])
    assert km.method == "no-events" and km.time.size == 0 and km.n_censored == 3


def make_trace(runs):
    """Trace table from {seed: (initial particles, outflow per step)}."""
    frames = []
    for seed, (initial, outflow) in runs.items():
        outflow = np.asarray(outflow, dtype=np.int64)
        frames.append(
            pd.DataFrame(
                {
                    "seed": seed,
                    "step": np.arange(1, outflow.size + 1),
                    "outflow": outflow,
                    "particles": initial - np.cumsum(outflow),
                    "moving": 0,
                }
            )
        )
    return pd.concat(frames, ignore_index=True)


def brute_first_clog(initial, outflow, steps, quiet):
    """The definition, step by step: the first t with no exit in [t, t + quiet) while particles
    remain, the window inside the run; steps after the trace's end have no exits. A run that
    empties first is censored at its last exit (every later window start is empty or holds
    that exit), one that does neither at the last window start that fits."""
    out = np.zeros(steps + 1, dtype=np.int64)
    out[1 : len(outflow) + 1] = outflow
    left = initial - np.cumsum(out)  # left[t] = particles after step t (left[0] = initial)
    for t in range(1, steps + 2):
        if left[t - 1] == 0:  # emptied at its last exit, step t - 1
            return t - 1, False, "emptied"
        if t <= steps - quiet + 1 and out[t : t + quiet].sum() == 0:
            return t, True, "clogged"
    return steps - quiet + 1, False, "end"


def test_first_clog_hand_examples():
    steps, quiet = 100, 10
    runs = {
        0: (50, [1] * 20 + [0] * 5),  # last exit 20, stopped early at 25: clog at 21
        1: (50, [1] * 5 + [0] * 12 + [1] * 3),  # a 12-step pause from step 6: clog at 6
        2: (50, [0] * 30),  # nothing ever left: clog at step 1
        3: (4, [1, 1, 0, 1, 1] + [0] * 5),  # emptied at step 5: censored there
        4: (80, ([1] + [0] * 8) * 11 + [1]),  # pauses of 8 < 10 steps to the end: censored
        5: (50, [0] * 89 + [1] + [0] * 10),  # last exit 90: window 91..100 fits: clog at 91
        6: (50, [0] * 90 + [1] + [0] * 9),  # last exit 91: 92..101 does not fit: censored
        7: (0, [0] * 10),  # no particles: never at risk
    }
    fc = first_clog(make_trace(runs), steps, quiet).set_index("seed")
    assert fc.loc[0, ["time", "clogged", "end"]].tolist() == [21, True, "clogged"]
    assert fc.loc[1, ["time", "clogged", "end", "exits_before"]].tolist() == [6, True, "clogged", 5]
    assert fc.loc[2, ["time", "clogged", "end", "exits_before"]].tolist() == [1, True, "clogged", 0]
    assert fc.loc[3, ["time", "clogged", "end"]].tolist() == [5, False, "emptied"]
    assert fc.loc[4, ["time", "clogged", "end"]].tolist() == [91, False, "end"]
    assert fc.loc[5, ["time", "clogged"]].tolist() == [1, True]  # 89 quiet steps from step 1
    assert fc.loc[6, ["time", "clogged"]].tolist() == [1, True]
    assert fc.loc[7, ["time", "clogged", "end"]].tolist() == [0, False, "empty-start"]
    assert fc["initial_particles"].tolist() == [50, 50, 50, 4, 80, 50, 50, 0]
    # the boundary of the window: the last exit at steps - quiet clogs (the summary's jammed:
    # steps - last_exit >= quiet), one step later it does not
    late = {0: (200, [1] * 90 + [0] * 10), 1: (200, [1] * 91 + [0] * 9)}
    fc = first_clog(make_trace(late), steps, quiet).set_index("seed")
    assert fc.loc[0, ["time", "clogged"]].tolist() == [91, True]
    assert fc.loc[1, ["time", "clogged", "end"]].tolist() == [91, False, "end"]


def test_first_clog_matches_the_definition_on_random_traces():
    # bursty random outflows: runs of exits with pauses of geometric length (mean 4), so that
    # pauses of >= quiet = 8 steps occur in some runs and not in others; some runs empty
    rng = np.random.default_rng(5)
    steps, quiet = 120, 8
    runs = {}
    for seed in range(300):
        initial = int(rng.integers(1, 150))
        out, left = [], initial
        length = steps if seed % 2 else int(rng.integers(1, steps + 1))
        while len(out) < length:
            k = min(left, int(rng.random() < 0.7))
            out.append(k)
            left -= k
            if rng.random() < 0.05:
                out += [0] * int(rng.geometric(1 / 4))
        runs[seed] = (initial, out[:steps])
    fc = first_clog(make_trace(runs), steps, quiet).set_index("seed")
    ends = set()
    for seed, (initial, out) in runs.items():
        t, clogged, end = brute_first_clog(initial, out, steps, quiet)
        assert fc.loc[seed, ["time", "clogged", "end"]].tolist() == [t, clogged, end], seed
        ends.add(end)
    assert ends == {"clogged", "emptied", "end"}


def test_first_clog_feeds_the_survival_fits():
    # a degenerate sweep point: every run clogs at step 1, and one where none clogs
    steps, quiet = 50, 10
    fc = first_clog(make_trace({s: (5, [0] * 10) for s in range(6)}), steps, quiet)
    assert clog_time(fc["time"], fc["clogged"]).status == "all-first-step"
    fc = first_clog(make_trace({s: (500, [1] * 50) for s in range(6)}), steps, quiet)
    r = clog_time(fc["time"], fc["clogged"])
    assert r.status == "no-clog" and r.exposure == 6 * (steps - quiet + 1)
    assert kaplan_meier(fc["time"], fc["clogged"]).method == "no-events"


def test_first_clog_errors():
    trace = make_trace({0: (5, [1, 0, 0])})
    with pytest.raises(ValueError, match="quiet_steps"):
        first_clog(trace, 10, 0)
    with pytest.raises(ValueError, match="no quiet window"):
        first_clog(trace, 10, 11)
    with pytest.raises(ValueError, match="record-every 1"):
        first_clog(trace[trace["step"] != 2], 10, 2)
    with pytest.raises(ValueError, match="record-every 1"):
        first_clog(trace, 2, 1)  # trace longer than the run
    with pytest.raises(ValueError, match="lacks columns"):
        first_clog(trace.drop(columns="outflow"), 10, 2)


def censored_sample(rng, n, tau=100.0, length=150):
    """First-clog steps of n runs of `length` steps, clogging at rate 1 / tau (geometric)."""
    x = np.ceil(rng.exponential(tau, n))
    return np.minimum(x, length), x <= length


def test_clog_time_coverage_and_width():
    # 200 repetitions of 40 runs, tau = 100, runs of 150 steps (E[clogs] = 40 (1 - e^-1.5) =
    # 31). Binomial s.e. of the coverage of a 95 % interval over 200 repetitions is 0.015: a
    # correct interval covers in at least 0.95 - 3 s.e. = 0.905 of them. It must not buy that by
    # width: the mean relative width is within 25 % of the asymptotic 2 sinh(z / sqrt(E d)) =
    # 0.72 (the exact interval's extra degrees of freedom add ~10 %).
    rng = np.random.default_rng(2024)
    hits, widths = 0, []
    for _ in range(200):
        t, e = censored_sample(rng, 40)
        r = clog_time(t, e)
        assert r.status == "ok" and r.method == "chi-square-exact"
        assert r.low <= r.tau <= r.high
        assert r.tau == pytest.approx(t.sum() / e.sum())
        hits += r.low <= 100.0 <= r.high
        widths.append((r.high - r.low) / 100.0)
    assert hits / 200 >= 0.95 - 3 * math.sqrt(0.95 * 0.05 / 200)
    expected = 2 * math.sinh(Z95 / math.sqrt(40 * (1 - math.exp(-1.5))))
    assert abs(np.mean(widths) / expected - 1) < 0.25


def test_clog_time_large_sample_recovers_tau():
    # 4000 runs: ~3100 clogs, relative s.e. of tau 1 / sqrt(3100) = 1.8 %. The ceil() of the
    # exponential (steps) shifts the mean by +0.5 step (0.5 %). 4 s.e. = 7 %.
    rng = np.random.default_rng(9)
    t, e = censored_sample(rng, 4000)
    r = clog_time(t, e)
    assert isinstance(r, ClogTime)
    assert abs(r.tau / 100.0 - 1) < 4 / math.sqrt(e.sum())
    assert r.rate == pytest.approx(1 / r.tau)
    assert r.rate_low == pytest.approx(1 / r.high) and r.rate_high == pytest.approx(1 / r.low)
    assert r.exposure == t.sum() and r.n_clogs == e.sum() and r.n_runs == 4000


def test_clog_time_no_clog_is_labelled_lower_bound():
    r = clog_time([500, 500, 500, 500], [0, 0, 0, 0])
    assert r.status == "no-clog" and r.method == "chi-square-lower-bound"
    assert r.tau == r.low == pytest.approx(2000 / math.log(2 / 0.05))  # 2T / chi2_{0.975}(2)
    assert r.high == math.inf
    assert (r.rate, r.rate_low) == (0.0, 0.0) and r.rate_high == pytest.approx(1 / r.low)
    for v in r[:6]:
        assert not math.isnan(v)


def test_clog_time_all_at_first_step():
    r = clog_time(np.ones(10), np.ones(10, bool))
    assert r.status == "all-first-step" and r.method == "clopper-pearson-geometric"
    assert (r.tau, r.low) == (1.0, 1.0)
    assert r.high == pytest.approx(0.025 ** (-1 / 10))  # 1 / (Clopper-Pearson lower bound of q)
    # continuous times: no special case, the plain exact interval
    c = clog_time(np.ones(10), np.ones(10, bool), discrete=False)
    assert c.status == "ok" and c.low < 1.0 < c.high


def test_exponential_gof_size_under_exponential():
    # Under the exponential law the LR test rejects at the 5 % level in 5 % of samples; over 200
    # samples the binomial s.e. is 0.015, so the rate lies in [0.05 - 3 s.e., 0.05 + 3 s.e.]. A
    # test that ignored censoring (treating censored runs as clogs) rejects in ~70 % here.
    rng = np.random.default_rng(77)
    rejections = 0
    for _ in range(200):
        t, e = censored_sample(rng, 60)
        g = exponential_gof(t, e)
        assert g.status == "ok" and g.statistic >= 0
        rejections += g.p_value < 0.05
    band = 3 * math.sqrt(0.05 * 0.95 / 200)
    assert 0.05 - band <= rejections / 200 <= 0.05 + band


def test_exponential_gof_rejects_weibull_shape_two():
    # Weibull shape 2, scale 100, 150 runs censored at 150 steps (~130 clogs). The shape MLE
    # has s.e. about 0.78 k / sqrt(d) ~ 0.14, the scale 1.05 / (k sqrt(d)) ~ 4.6 % (relative;
    # uncensored asymptotics, censoring at 1.5 scales adds little). The LR statistic is ~74 on
    # average and > 40 in 100 of 100 simulated samples (p < 1e-9), so p < 1e-4 is far inside the
    # power of the test.
    rng = np.random.default_rng(3)
    x = np.ceil(100.0 * rng.weibull(2.0, 150))
    t, e = np.minimum(x, 150), x <= 150
    g = exponential_gof(t, e)
    assert isinstance(g, ExponentialGoF) and g.status == "ok"
    assert g.p_value < 1e-4
    assert abs(g.shape - 2.0) < 4 * 0.78 * 2.0 / math.sqrt(e.sum())
    assert abs(g.scale / 100.0 - 1) < 4 * 1.05 / (2.0 * math.sqrt(e.sum()))
    # the exponential sample of the same size is not rejected at this level
    t2, e2 = censored_sample(rng, 150)
    assert exponential_gof(t2, e2).p_value > 1e-4


def test_exponential_gof_degenerate():
    g = exponential_gof([5, 9, 100], [1, 1, 0])
    assert g.status == "too-few-clogs" and (g.statistic, g.p_value) == (0.0, 1.0)
    g = exponential_gof(np.ones(8), np.ones(8, bool))  # all at one step: shape runs to its bound
    assert g.status == "shape-at-bound" and np.isfinite(g.statistic) and np.isfinite(g.p_value)
