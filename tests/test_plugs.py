"""Plug and gap analysis of the pipe's waves (lga.analysis.plugs), on synthetic data with known answers."""

import numpy as np
import pytest

from lga.analysis.flux import boundary_flux, vertical_flux
from lga.analysis.plugs import (
    bimodality_coefficient,
    front_fields,
    otsu_threshold,
    plug_gap_summary,
)


def test_boundary_flux_sums_to_vertical_flux_on_random_grids():
    rng = np.random.default_rng(0)
    grids = rng.integers(0, 128, size=(5, 12, 6), dtype=np.uint8)
    grids[:, :, 0] |= 0x80  # a wall column
    grids[:, :, -1] |= 0x80
    F = boundary_flux(grids)
    assert F.shape == (5, 12) and F.dtype == np.int64
    assert np.allclose(F.sum(-1) / 12, vertical_flux(grids))
    Fo = boundary_flux(grids, periodic=False)
    assert np.allclose(Fo.sum(-1) / 11, vertical_flux(grids, periodic=False))
    assert np.all(Fo[:, 0] == 0)  # nothing crosses the top edge of an open column


def _crossings_one_by_one(grid, periodic):
    """Boundary fluxes of one byte grid, particle by particle (the rule of boundary_flux)."""
    from lga.model.lattice import neighbour_offset, opposite

    H, W = grid.shape
    F = np.zeros(H, dtype=np.int64)
    for r in range(H):
        for c in range(W):
            for d in range(1, 7):
                if not (grid[r, c] >> d) & 1:
                    continue
                dr, dc = neighbour_offset(opposite(d), c)
                rs, cs = r + dr, c + dc
                if dr == 0 or not 0 <= cs < W or (not periodic and not 0 <= rs < H):
                    continue
                if grid[rs % H, cs] >> 7:
                    continue  # reflected: its source is solid
                if dr == -1:
                    F[r] += 1  # from the row above, down across boundary r
                else:
                    F[(r + 1) % H] -= 1  # from the row below, up across boundary r + 1
    return F


@pytest.mark.parametrize("periodic", [True, False])
def test_boundary_flux_counts_every_particle_as_one_by_one(periodic):
    rng = np.random.default_rng(5)
    grids = rng.integers(0, 128, size=(4, 11, 7), dtype=np.uint8)
    grids |= (rng.random(grids.shape) < 0.15).astype(np.uint8) << 7  # walls and locks
    F = boundary_flux(grids, periodic=periodic)
    want = np.stack([_crossings_one_by_one(g, periodic) for g in grids])
    assert np.array_equal(F, want)


def test_boundary_flux_single_particles():
    g = np.zeros((8, 4), dtype=np.uint8)
    g[3, 1] = 1 << 4  # moving down, came from row 2 of its column: boundary 3, +1
    F = boundary_flux(g)
    assert F[3] == 1 and np.count_nonzero(F) == 1
    g = np.zeros((8, 4), dtype=np.uint8)
    g[3, 1] = 1 << 1  # moving up, came from row 4: boundary 4, -1
    F = boundary_flux(g)
    assert F[4] == -1 and np.count_nonzero(F) == 1
    g = np.zeros((8, 4), dtype=np.uint8)
    g[0, 2] = 1 << 4  # across the seam of the ring: from row 7 into row 0, boundary 0
    assert boundary_flux(g)[0] == 1
    g[7, 2] = 0x80  # its source is solid: it was reflected, it did not cross
    assert boundary_flux(g)[0] == 0
    g = np.zeros((8, 4), dtype=np.uint8)
    g[3, 1] = 1  # a rest particle does not move
    assert not boundary_flux(g).any()


def test_otsu_threshold_splits_two_groups():
    rng = np.random.default_rng(1)
    v = np.concatenate([rng.normal(0.5, 0.05, 4000), rng.normal(1.0, 0.05, 2000)])
    t = otsu_threshold(v)
    assert 0.65 < t < 0.85  # 3 s.d. from each mean
    with pytest.raises(ValueError):
        otsu_threshold([1.0, 1.0])


def test_bimodality_coefficient_known_values():
    # 200,000 draws: the sample coefficient is within 0.01 of its limit (its s.d. ~ 1e-3)
    rng = np.random.default_rng(2)
    assert bimodality_coefficient(rng.normal(size=200_000)) == pytest.approx(1 / 3, abs=0.01)
    assert bimodality_coefficient(rng.uniform(size=200_000)) == pytest.approx(5 / 9, abs=0.01)
    two = np.concatenate([rng.normal(0, 0.1, 100_000), rng.normal(1, 0.1, 100_000)])
    assert bimodality_coefficient(two) > 0.8
    assert np.isnan(bimodality_coefficient([1.0, 2.0]))


def moving_plugs(v_upper, v_lower, H=800, T=800, lo=0.5, hi=1.0):
    """(T, H) densities: 3 plugs (density hi, unequal widths and spacings, so that no shift
    maps the pattern onto itself) in a gap (lo); each plug's top row moves at v_upper and its
    bottom row at v_lower rows per step (a plug grows when they differ)."""
    t = np.arange(T)[:, None]
    y = np.arange(H)[None, :]
    rho = np.full((T, H), lo)
    for start, width0 in ((100, 20), (330, 30), (610, 15)):
        top = start + v_upper * t
        height = width0 + (v_lower - v_upper) * t
        inside = ((y - top) % H) < height
        rho[inside] = hi
    return rho


@pytest.mark.parametrize(("vu", "vl"), [(-0.13, -0.13), (-0.2, -0.1)])
def test_front_speeds_of_synthetic_plugs(vu, vl):
    rho = moving_plugs(vu, vl)
    r = plug_gap_summary(rho, block=20, skip=0)
    # noiseless two-level field: the classes are exact, so are their densities
    assert r.rho_plug == pytest.approx(1.0, abs=0.02) and r.rho_gap == pytest.approx(0.5, abs=0.02)
    assert r.plugs == pytest.approx(3.0, abs=0.1)
    # block means smear a moving edge over block * |v| rows; the ridge follows its centre. The
    # front moves 2.6-4 rows per block, so 10 lags span 26-40 rows: a quantised position (+-0.5
    # row) gives an error below 0.5 / 26 rows per block = 0.001 rows per step
    assert r.c_upper == pytest.approx(vu, abs=0.003)
    assert r.c_lower == pytest.approx(vl, abs=0.003)
    assert r.upper_status == r.lower_status == "ok"
    assert np.isnan(r.q_plug) and np.isnan(r.c_rh)  # no grids, no fluxes


def test_front_fields_mark_the_edges():
    m = np.zeros((1, 20), dtype=bool)
    m[0, 5:9] = True
    up, low = front_fields(m, sigma=0.5)
    assert np.argmax(up[0]) == 5 and np.argmax(low[0]) == 8


def test_branch_fluxes_and_rankine_hugoniot_speed():
    # grids on a 60 x 4 ring: gap rows hold 2 movers in channel 4 (each crosses the boundary
    # above its row: flux 2 per row, q = 2 / 4 = 0.5), plug rows 4 rest particles (flux 0).
    # Row densities match: 0.5 in gaps, 1.0 in plugs. q_plug - q_gap = -0.5 over
    # rho_plug - rho_gap = 0.5: c_rh = -1 exactly.
    H, W, block, nb = 60, 4, 5, 30
    plug = np.zeros(H, dtype=bool)
    plug[10:25] = True
    plug[40:50] = True
    grid = np.zeros((H, W), dtype=np.uint8)
    grid[plug] = 1
    grid[~plug, :2] = 1 << 4
    T = block * nb
    rho = np.where(plug, 1.0, 0.5)[None, :].repeat(T, axis=0)
    steps = np.arange(5, T + 1, 5)
    snaps = np.repeat(grid[None], steps.size, axis=0)
    r = plug_gap_summary(rho, snaps, steps, fluid_per_row=W, block=block, skip=0)
    assert r.rho_plug == 1.0 and r.rho_gap == 0.5
    assert r.q_gap == 0.5 and r.q_plug == 0.0
    assert r.c_rh == -1.0
    assert r.plug_fraction == pytest.approx(25 / 60)


def test_plug_gap_summary_flat_and_short():
    with pytest.raises(ValueError, match="records"):
        plug_gap_summary(np.random.default_rng(0).random((100, 50)), block=20, skip=0)
