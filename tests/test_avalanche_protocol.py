"""The avalanche protocol: recirculating inlet and clog breaking (docs/model.md, Boundaries)."""

import subprocess
import sys

import numpy as np

from lga.options import RunOptions
from lga.sim import run_scene

SMALL = {"H": 60, "W": 16, "outlet_width": 3, "density": 0.3, "recirculate": True,
         "clog_steps": 50}  # fmt: skip


def test_recirculation_conserves_particles_and_records_every_clog():
    """Every particle that leaves re-enters in the same step (the count is constant at every
    record); each clog is declared exactly clog_steps after the last exit (or after the
    previous break when the pulse did not restart the flow); the avalanche sizes add up to the
    exits before the last clog; restarts come after their break."""
    res = run_scene("jam", SMALL, RunOptions(steps=20_000, seeds=[0, 1], record_every=1))
    o = res.output
    assert (o.rec_part[:, :20_000] == o.initial[:, None]).all()
    assert (o.pending == 0).all()
    av = res.avalanches()
    assert len(av["size"]) > 20  # the protocol ran: many clogs in 20,000 steps
    for j, seed in enumerate(res.seeds):
        sel = av["seed"] == seed
        size, last, brk, restart = (
            av[k][sel] for k in ("size", "last_exit_step", "break_step", "restart_step")
        )
        assert (np.diff(brk) > 0).all()
        flowing = size > 0
        assert (brk[flowing] - last[flowing] == 50).all()
        assert (brk[~flowing] - last[~flowing] >= 50).all()
        ok = restart >= 0
        assert (restart[ok] > brk[ok]).all()
        # exits before the last break are the avalanches; the rest came after it
        trace_out = o.rec_out[j, : int(o.n_rec[j])]
        steps = o.rec_step[j, : int(o.n_rec[j])]
        assert size.sum() == trace_out[steps <= brk[-1]].sum()
        assert o.exits[j] == trace_out.sum()


def test_without_recirculation_nothing_changes():
    """recirculate = false is the earlier scene: same streams, same results."""
    base = {k: v for k, v in SMALL.items() if k not in ("recirculate", "clog_steps")}
    a = run_scene("jam", base, RunOptions(steps=500, seeds=[0], record_every=1))
    b = run_scene(
        "jam", {**base, "recirculate": False}, RunOptions(steps=500, seeds=[0], record_every=1)
    )
    assert np.array_equal(a.output.final, b.output.final)
    assert a.output.avalanches is None


def test_avalanches_output_needs_recirculation(tmp_path):
    out = tmp_path / "a.parquet"
    r = subprocess.run([sys.executable, "-m", "lga", "run", "jam", "--steps", "10",
                        "--avalanches", str(out)], capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "recirculate" in lines[0]
    assert not out.exists()
