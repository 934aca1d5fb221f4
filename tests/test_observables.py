"""Known answers for the helpers that slow physics checks compare against: the expected ensemble
entropy, the equilibrium occupancy, the Fig. 13 shape comparison, and the GIF frames.

Each expected value is worked out by hand in the test from its definition, so a wrong formula
in the helper (a slow assertion's yardstick) fails here in milliseconds.
"""

import math

import numpy as np
import pytest
from PIL import Image

from lga.analysis.reference import FIG13_FLOW, fig13_shape
from lga.observables import ensemble_entropy, equilibrium_occupancy, expected_entropy
from lga.render import PALETTE, raster, raster_codes, write_gif

LN2 = math.log(2.0)


# ------------------------------------------------------------------------- expected entropy
def test_expected_entropy_of_one_run_is_zero():
    """One run: every P_i is 0 or 1, and 0 ln 0 = 1 ln 1 = 0."""
    assert expected_entropy(0.3, runs=1, cells=50) == (0.0, 0.0)


def test_expected_entropy_of_two_runs_at_one_half():
    """K ~ Binomial(2, 1/2): P = 0, 1/2, 1 with probabilities 1/4, 1/2, 1/4. -P ln P is
    ln2 / 2 at P = 1/2 only, so E = ln2 / 4; the binary entropy is ln 2 at P = 1/2, E = ln2 / 2."""
    e1, e2 = expected_entropy(0.5, runs=2, cells=10)
    assert e1 == pytest.approx(10 * LN2 / 4, rel=1e-12)
    assert e2 == pytest.approx(10 * LN2 / 2, rel=1e-12)


def test_expected_entropy_sums_over_cells_given_one_by_one():
    """Per-cell q: the sum of each cell's expectation. q = 0 and q = 1 give nothing (every
    run agrees), q = 1/2 gives the two-run value above."""
    e1, e2 = expected_entropy(np.array([0.0, 1.0, 0.5, 0.5]), runs=2)
    assert e1 == pytest.approx(2 * LN2 / 4, rel=1e-12)
    assert e2 == pytest.approx(2 * LN2 / 2, rel=1e-12)


def test_expected_entropy_matches_the_ensemble_entropy_of_many_samples():
    """Monte Carlo: 4000 draws of 3 runs x 1 cell at q = 0.3; the mean of ensemble_entropy's
    values is within 4 standard errors of the exact expectation (fixed seed)."""
    rng = np.random.default_rng(7)
    occ = rng.random((4000, 3, 1, 1, 1)) < 0.3  # (draw, run, T=1, H=1, W=1)
    values = np.array([ensemble_entropy(o)[0][0] for o in occ])
    exact = expected_entropy(0.3, runs=3, cells=1)[0]
    assert abs(values.mean() - exact) < 4 * values.std(ddof=1) / math.sqrt(len(values))


# ------------------------------------------------------------------------- occupancy
@pytest.mark.parametrize(
    ("particles", "fluid", "expected"),
    [(0, 10, 0.0), (60, 10, 1.0), (10, 10, 1 - (5 / 6) ** 6), (30, 10, 1 - 0.5**6)],
)
def test_equilibrium_occupancy(particles, fluid, expected):
    """f = particles / (6 fluid) per channel; a cell is empty when its six channels are."""
    assert equilibrium_occupancy(particles, fluid) == pytest.approx(expected, rel=1e-12)


# ------------------------------------------------------------------------- Fig. 13 shape
def test_fig13_shape_of_the_authors_own_curve():
    """The read-off curve itself, scaled: RMSE 0, the tail the mean of its values at 0.9 and
    1.0, the peak the scale, and the normalised values the read-off ones."""
    d = np.array(sorted(FIG13_FLOW))
    f = 3.0 * np.array([FIG13_FLOW[x] for x in d])
    shape = fig13_shape(d[::-1], f[::-1])  # any order
    assert shape["rmse"] == pytest.approx(0.0, abs=1e-15)
    assert shape["tail"] == pytest.approx((FIG13_FLOW[0.9] + FIG13_FLOW[1.0]) / 2, rel=1e-12)
    assert shape["peak"] == 3.0
    assert shape["normalised"] == pytest.approx(FIG13_FLOW, rel=1e-12)


def test_fig13_shape_of_a_flat_curve_takes_the_nearest_density():
    """A flat curve at two densities (0.1 and 0.6): every read-off density takes the flow of
    the nearer one, normalised 1; the RMSE is that of 1 - the read-off values."""
    shape = fig13_shape([0.1, 0.6], [2.0, 2.0])
    paper = np.array([FIG13_FLOW[x] for x in sorted(FIG13_FLOW)])
    assert shape["rmse"] == pytest.approx(float(np.sqrt(np.mean((1 - paper) ** 2))), rel=1e-12)
    assert math.isnan(shape["tail"])  # no density >= 0.9


def test_fig13_shape_refuses_what_it_cannot_normalise():
    with pytest.raises(ValueError, match="no flow"):
        fig13_shape([0.1, 0.2], [0.0, 0.0])
    with pytest.raises(ValueError, match="non-empty"):
        fig13_shape([], [])


# ------------------------------------------------------------------------- the GIF
def test_gif_frames_are_the_rasters_of_the_snapshots(tmp_path):
    """Every frame of the GIF, scaled back, is the raster of its snapshot: the frame count, the
    size (2 x scale columns and scale rows a raster pixel), and each pixel's colour."""
    rng = np.random.default_rng(3)
    cells = rng.integers(0, 128, size=(3, 5, 4), dtype=np.uint8)  # 3 frames of 5 x 4 cells
    cells[:, 0, :] = 0x80  # a wall row
    locked = np.zeros(cells.shape, dtype=bool)
    locked[1, 2, 1] = True
    frames = [raster(cells[t], locked[t]) for t in range(3)]
    scale = 2
    path = tmp_path / "a.gif"
    write_gif(frames, path, fps=5, scale=scale)
    with Image.open(path) as gif:
        assert gif.n_frames == 3
        for t in range(3):
            gif.seek(t)
            rgb = np.asarray(gif.convert("RGB"))
            assert rgb.shape == (scale * frames[t].shape[0], 2 * scale * frames[t].shape[1], 3)
            assert np.array_equal(rgb[::scale, :: 2 * scale], frames[t])
            assert gif.info["duration"] == 200


def test_raster_codes_follow_the_cells():
    """Codes: particle counts, walls, the locked cell, and the half-cell offset of odd columns."""
    cells = np.array([[0b0000011, 0x80], [0b1111111, 0]], dtype=np.uint8)
    locked = np.array([[False, False], [False, True]])
    codes = raster_codes(cells, locked)
    assert codes.shape == (5, 2)
    assert codes[:, 0].tolist() == [2, 2, 7, 7, -1]  # even column: rows 0-3, pad below
    assert codes[:, 1].tolist() == [-1, 8, 8, 9, 9]  # odd column: pad above, wall, locked
    assert np.array_equal(raster(cells, locked)[0, 0], PALETTE[2])
