"""The one-parameter profile-likelihood interval (lga.analysis.profile), on costs with known
intervals: a parabola (closed, open at an end), and a cost with two dips, where the bracketing
rules differ in the crossing they take."""

import math

import numpy as np
import pytest

from lga.analysis.profile import EDGES, profile_interval

GRID = np.linspace(0.0, 10.0, 101)


def parabola(mu, sigma):
    return lambda t: ((t - mu) / sigma) ** 2


@pytest.mark.parametrize("edges", EDGES)
def test_a_parabola_gives_mu_plus_minus_sigma_sqrt_threshold(edges):
    # mu off the grid (step 0.1): the refinement finds it to its tolerance, the edges to brentq's
    mu, sigma, thr = 3.14159, 0.7, 3.841
    pi = profile_interval(parabola(mu, sigma), GRID, thr, edges=edges)
    half = sigma * math.sqrt(thr)
    assert pi.estimate == pytest.approx(mu, abs=1e-6)
    assert pi.low == pytest.approx(mu - half, abs=1e-9)
    assert pi.high == pytest.approx(mu + half, abs=1e-9)
    assert not pi.low_open and not pi.high_open
    assert pi.minimum == pytest.approx(0.0, abs=1e-12)
    assert GRID[pi.index] == pytest.approx(3.1)
    np.testing.assert_array_equal(pi.values, parabola(mu, sigma)(GRID))


@pytest.mark.parametrize("edges", EDGES)
def test_an_interval_that_reaches_the_end_of_the_grid_is_open(edges):
    pi = profile_interval(parabola(0.5, 2.0), GRID, 3.841, edges=edges)
    assert pi.low_open and pi.low == GRID[0]
    assert not pi.high_open and pi.high == pytest.approx(0.5 + 2.0 * math.sqrt(3.841), abs=1e-9)
    flat = profile_interval(lambda t: 0.0 * t, GRID, 1.0, edges=edges)
    assert flat.low_open and flat.high_open and (flat.low, flat.high) == (0.0, 10.0)


def test_with_two_dips_nearest_takes_the_piece_of_the_minimum_and_hull_the_hull():
    def cost(t):
        return min((t - 3.0) ** 2, 0.5 + (t - 7.0) ** 2)

    near = profile_interval(cost, GRID, 1.0, edges="nearest")
    hull = profile_interval(cost, GRID, 1.0, edges="hull")
    assert near.estimate == hull.estimate == pytest.approx(3.0, abs=1e-6)
    assert (near.low, near.high) == pytest.approx((2.0, 4.0), abs=1e-9)
    assert (hull.low, hull.high) == pytest.approx((2.0, 7.0 + math.sqrt(0.5)), abs=1e-9)


def test_given_values_are_used_and_checked():
    cost = parabola(4.0, 1.0)
    a = profile_interval(cost, GRID, 2.0)
    b = profile_interval(cost, GRID, 2.0, values=[cost(g) for g in GRID])
    assert a[:7] == b[:7]
    # the grid's values are taken as given: only the refinement and the edges call the cost
    calls = []
    profile_interval(lambda t: calls.append(t) or cost(t), GRID, 2.0, values=cost(GRID))
    assert 0 < len(calls) < GRID.size
    assert min(calls) >= 2.5 and max(calls) <= 5.5  # within the edges' brackets only
    with pytest.raises(ValueError, match="shape"):
        profile_interval(cost, GRID, 2.0, values=[0.0, 1.0])
    with pytest.raises(ValueError, match="edges"):
        profile_interval(cost, GRID, 2.0, edges="outer")
