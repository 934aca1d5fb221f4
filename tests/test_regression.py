"""Exact regression: seeded runs of every scene equal the stored fixtures bit for bit."""

import numpy as np

from .regression import FIXTURE, compute


def test_seeded_runs_equal_the_stored_fixtures():
    stored = dict(np.load(FIXTURE, allow_pickle=False))
    now = compute()
    assert set(now) == set(stored)
    for key, arr in now.items():
        assert np.array_equal(arr, stored[key]), f"{key} changed (see tests/regression.py)"
