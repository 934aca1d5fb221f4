"""A pipe point measured in memory (lga.studies.pipe) writes the run summary that the sweep's own
simulation job (``lga run --summary``, lga.sweeps.batch) would write: same rows, same metadata."""

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from lga import io
from lga.studies.pipe import PointRun, fit_flux, measure, summary_result

VALUES = {"H": "200", "W": "10", "g": "0.2", "p": "0.1", "friction": "false", "density": "0.5"}
RUN = PointRun(steps=2000, seeds=3, master_seed=7, flux_every=10, record_every=0, quiet_steps=50)


def test_measured_point_writes_the_summary_of_lga_run(tmp_path):
    cols, res = measure("pipe", VALUES, RUN)
    ours = tmp_path / "ours.parquet"
    io.write_result(summary_result(res, RUN), {"summary": ours})
    theirs = tmp_path / "theirs.parquet"
    sets = [arg for key, value in VALUES.items() for arg in ("--set", f"{key}={value}")]
    subprocess.run(
        [
            sys.executable,
            "-m",
            "lga",
            "run",
            "pipe",
            *sets,
            "--seeds",
            "0-2",
            "--steps",
            "2000",
            "--master-seed",
            "7",
            "--quiet-steps",
            "50",
            "--no-progress",
            "--summary",
            str(theirs),
        ],
        check=True,
        capture_output=True,
    )
    pd.testing.assert_frame_equal(io.read_frame(ours), io.read_frame(theirs))
    assert io.read_meta(ours) == io.read_meta(theirs)
    # and the measurement itself: one row per run, the flux sampled after the first steps
    assert list(cols["seed"]) == [0, 1, 2]
    assert np.all(cols["flux_samples"] > 0)
    assert np.all((cols["moving_fraction"] > 0) & (cols["moving_fraction"] <= 1))


# ---- the flux-density fit (fit_flux) -------------------------------------------------------


def test_fit_flux_recovers_a_known_relation_and_its_slope():
    """q = rho (1 - rho) + noise (s.d. 0.01, 10 seeds): the AIC picks a low degree, the fit and
    its slope are within a few band widths of the truth, and the band covers the truth at
    most densities (95 % pointwise bands; the grid points are strongly correlated)."""
    rng = np.random.default_rng(1)
    rho = np.linspace(0.1, 1.0, 10)
    per = [r * (1 - r) + rng.normal(0, 0.01, 10) for r in rho]
    fit = fit_flux(rho, per, n_resamples=400, seed=0)
    assert fit.degree in (2, 3)
    assert 0.2 < fit.chi2 / fit.dof < 3
    truth = 1 - 2 * fit.grid
    inside = (fit.slope_low <= truth) & (truth <= fit.slope_high)
    assert inside.mean() > 0.7
    half = 0.5 * (fit.slope_high - fit.slope_low)
    assert np.all(np.abs(fit.slope - truth) < 4 * half + 1e-3)
    vt = fit.grid * (1 - fit.grid)
    assert np.max(np.abs(fit.value - vt)) < 0.01
    assert np.all(fit.value_low <= fit.value + 1e-12) and np.all(
        fit.value <= fit.value_high + 1e-12
    )


def test_fit_flux_band_shrinks_with_more_seeds_and_checks_input():
    rng = np.random.default_rng(2)
    rho = np.linspace(0.1, 1.0, 8)
    few = fit_flux(rho, [r * (1 - r) + rng.normal(0, 0.01, 4) for r in rho], n_resamples=300)
    many = fit_flux(rho, [r * (1 - r) + rng.normal(0, 0.01, 64) for r in rho], n_resamples=300)
    width = lambda f: np.mean(f.slope_high - f.slope_low)  # noqa: E731
    assert width(many) < 0.5 * width(few)
    with pytest.raises(ValueError, match="2 seeds"):
        fit_flux([0.1, 0.2, 0.3], [[1.0], [1.0, 2.0], [1.0, 2.0]])
    with pytest.raises(ValueError, match="distinct"):
        fit_flux([0.1, 0.1, 0.3], [[1.0, 2.0]] * 3)
    with pytest.raises(ValueError, match="residual"):
        fit_flux([0.1, 0.2], [[1.0, 2.0]] * 2)
