"""The space-time helpers shared by lga.analysis.waves and lga.analysis.plugs
(lga.analysis.spacetime): the input check, the row shift of a mask and the opening."""

import numpy as np
import pytest

from lga.analysis.spacetime import as_spacetime, opening, shift_mask


def test_as_spacetime_checks_shape_and_values():
    x = as_spacetime([[1, 2, 3], [4, 5, 6]])
    assert x.dtype == float and x.shape == (2, 3)
    assert as_spacetime(np.ones((1, 3)), min_steps=1).shape == (1, 3)
    for bad, match in [(np.ones(5), "2-D"), (np.ones((1, 5)), "steps"), (np.ones((4, 2)), "rows")]:
        with pytest.raises(ValueError, match=match):
            as_spacetime(bad)
    with pytest.raises(ValueError, match="NaN"):
        as_spacetime([[1.0, np.nan, 2.0], [1.0, 1.0, 1.0]])


def test_shift_mask_on_a_ring_and_an_open_column():
    m = np.array([[True, False, False, True, False]])
    np.testing.assert_array_equal(
        shift_mask(m, 1, True, False), [[False, False, True, False, True]]
    )
    np.testing.assert_array_equal(
        shift_mask(m, 1, False, True), [[False, False, True, False, True]]
    )
    np.testing.assert_array_equal(
        shift_mask(m, -2, False, True), [[True, True, True, False, False]]
    )
    np.testing.assert_array_equal(
        shift_mask(m, 2, False, False), [[False, True, False, False, False]]
    )


def test_opening_keeps_runs_of_at_least_w_rows():
    row = [1, 1, 0, 1, 1, 1, 0, 1, 0, 0, 1, 1]
    m = np.array([row], dtype=bool)
    # on a ring the runs at the two ends join into one run of 3 rows
    np.testing.assert_array_equal(
        opening(m, 3, True, False)[0], np.array([1, 1, 0, 1, 1, 1, 0, 0, 0, 0, 1, 1], dtype=bool)
    )
    # on an open column they are two short runs, unless the rows beyond the ends count as True
    np.testing.assert_array_equal(
        opening(m, 3, False, False)[0], np.array([0, 0, 0, 1, 1, 1, 0, 0, 0, 0, 0, 0], dtype=bool)
    )
    np.testing.assert_array_equal(
        opening(m, 3, False, True)[0], np.array([1, 1, 0, 1, 1, 1, 0, 0, 0, 0, 1, 1], dtype=bool)
    )
    assert opening(m, 1, True, False) is m
