"""A pipe point measured in memory (lga.studies.pipe) writes the run summary that the sweep's own
simulation job (``lga run --summary``, lga.sweeps.batch) would write: same rows, same metadata."""

import subprocess
import sys

import numpy as np
import pandas as pd

from lga import io
from lga.studies.pipe import PointRun, measure, summary_result

VALUES = {"H": "200", "W": "10", "g": "0.2", "p": "0.1", "friction": "false", "density": "0.5"}
RUN = PointRun(steps=2000, seeds=3, master_seed=7, flux_every=10, record_every=0, quiet_steps=50)


def test_measured_point_writes_the_summary_of_lga_run(tmp_path):
    cols, res = measure("pipe", VALUES, RUN)
    ours = tmp_path / "ours.parquet"
    io.write_result(summary_result(res, RUN), {"summary": ours})
    theirs = tmp_path / "theirs.parquet"
    sets = [arg for key, value in VALUES.items() for arg in ("--set", f"{key}={value}")]
    subprocess.run(
        [sys.executable, "-m", "lga", "run", "pipe", *sets, "--seeds", "0-2", "--steps", "2000",
         "--master-seed", "7", "--quiet-steps", "50", "--no-progress", "--summary", str(theirs)],
        check=True, capture_output=True,
    )  # fmt: skip
    pd.testing.assert_frame_equal(io.read_frame(ours), io.read_frame(theirs))
    assert io.read_meta(ours) == io.read_meta(theirs)
    # and the measurement itself: one row per run, the flux sampled after the first steps
    assert list(cols["seed"]) == [0, 1, 2]
    assert np.all(cols["flux_samples"] > 0)
    assert np.all((cols["moving_fraction"] > 0) & (cols["moving_fraction"] <= 1))
