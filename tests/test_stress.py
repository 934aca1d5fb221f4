"""Stress matrix: extreme probabilities, densities and sizes run without NaN, overflow or lost
particles, with exact bookkeeping (left + exited = initial). The fast subset runs the generic
kernel (every rule compiled in) at the extreme values; the full matrix is marked slow."""

import itertools

import numpy as np
import pytest

from lga.engine import kernels
from lga.engine.simulate import Probabilities, simulate
from lga.model.scenes import build, initial_cells, resolve
from lga.options import RunOptions
from lga.sim import run_scene


def check_bookkeeping(out, steps):
    for j in range(len(out.initial)):
        n = int(out.n_rec[j])
        step = out.rec_step[j, :n]
        assert (np.diff(step) > 0).all() and step[-1] == out.stop_step[j] <= steps
        left = out.initial[j] - np.cumsum(out.rec_out[j, :n])
        assert (out.rec_part[j, :n] == left).all()
        assert (0 <= out.rec_mov[j, :n]).all() and (out.rec_mov[j, :n] <= left).all()
        assert out.exits[j] == out.rec_out[j, :n].sum() == out.initial[j] - left[-1]
        final_count = int(np.unpackbits((out.final[j] & 0x7F)[..., None], axis=-1).sum())
        assert final_count == out.initial[j] - out.exits[j]


EXTREMES = list(itertools.product((0.0, 1.0), (0.0, 1.0), (0.0, 1.0), (0.0, 1.0)))


@pytest.mark.parametrize("density", [0.0, 1.0])
def test_extreme_probabilities_on_the_generic_kernel(density):
    prm = resolve("jam", {"H": 40, "W": 12, "outlet_width": 4, "neck_length": 3})
    geo = build("jam", prm)
    generic = kernels.Rules(
        gravity=True,
        collisions=True,
        dissipation=True,
        friction=True,
        walls_random=True,
        outlets=True,
        periodic_y=False,
        periodic_x=False,
    )
    rng = np.random.default_rng(0)
    cells = np.stack([initial_cells(geo, density, rng) for _ in range(2)])
    for g, p, mu, rough in EXTREMES:
        out = simulate(
            geo,
            cells,
            np.array([1, 2], np.uint64),
            300,
            Probabilities(g, p, mu, rough),
            friction=True,
            rules=generic,
        )
        check_bookkeeping(out, 300)
        if density == 0:
            assert out.stop_step.max() == 1 and out.exits.sum() == 0


def test_three_by_three_grid_and_full_density():
    res = run_scene("box", {"H": 3, "W": 3, "fill_h": 1, "fill_w": 1, "density": 1.0},
                    RunOptions(steps=1000, seeds=[0, 1]))  # fmt: skip
    o = res.output
    assert (o.initial == 1).all()
    check_bookkeeping(o, 1000)


def test_jam_scene_at_density_zero_and_one():
    for rho in (0.0, 1.0):
        res = run_scene("jam", {"density": rho}, RunOptions(steps=2000, seeds=[0, 1]))
        check_bookkeeping(res.output, 2000)
        s = res.summary()
        assert np.isfinite(s["flow_rate"]).all()
        if rho == 0:
            assert (s["initial_particles"] == 0).all() and (s["stop_step"] == 1).all()
            assert not s["jammed"].any()


@pytest.mark.slow
@pytest.mark.parametrize("scene", ["box", "hopper", "pipe", "jam"])
def test_full_matrix_with_specialised_kernels(scene):
    small = {
        "box": {"H": 12, "W": 12, "fill_h": 5, "fill_w": 5},
        "hopper": {"H": 30, "W": 12, "outlet_width": 4},
        "pipe": {"H": 30, "W": 6},
        "jam": {"H": 30, "W": 12, "outlet_width": 4},
    }[scene]
    for (g, p, mu, rough), density in itertools.product(EXTREMES, (0.0, 0.5)):
        over = {**small, "g": g, "p": p, "mu": mu, "wall_roughness": rough, "density": density,
                "friction": mu > 0 and scene == "jam"}  # fmt: skip
        res = run_scene(scene, over, RunOptions(steps=200, seeds=[0]))
        check_bookkeeping(res.output, 200)


@pytest.mark.slow
def test_a_million_steps():
    res = run_scene(
        "pipe", {"H": 16, "W": 6}, RunOptions(steps=1_000_000, seeds=[0], record_every=1000)
    )
    o = res.output
    assert o.n_rec[0] == 1000 and (o.rec_part[0, :1000] == o.initial[0]).all()


@pytest.mark.slow
def test_a_4000_by_4000_grid():
    over = {"H": 4000, "W": 4000, "g": 0.2, "p": 0.1, "density": 0.2, "fill_h": 3998,
            "fill_w": 3998}  # fmt: skip
    res = run_scene("box", over, RunOptions(steps=3, seeds=[0], threads=2))
    check_bookkeeping(res.output, 3)
    assert res.output.initial[0] == round(0.2 * 3998 * 3998)
