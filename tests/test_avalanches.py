"""Avalanche records with censoring, the renewal mean and the size laws (lga.analysis.avalanches), on
synthetic data with known answers."""

import numpy as np
import pandas as pd
import pytest

from lga.analysis.avalanches import avalanche_records, censored_mean_size, fit_size_laws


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
