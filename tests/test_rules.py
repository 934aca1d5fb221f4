"""Exhaustive checks of the rule tables over all 128 cell states."""

from fractions import Fraction

import numpy as np
import pytest

from lga.model import rules
from lga.model.lattice import MOVING, neighbour, neighbour_offset, opposite
from lga.model.rules import bits, collision_probabilities, gravity_probabilities, mass, momentum

STATES = range(128)
P_VALUES = [Fraction(0), Fraction(1, 7), Fraction(1, 2), Fraction(1)]


def n_moving(s):
    return len(rules.moving_of(s))


@pytest.mark.parametrize("p", P_VALUES)
def test_collisions_conserve_mass_and_momentum_for_every_state(p):
    for s in STATES:
        dist = collision_probabilities(s, p)
        assert sum(dist.values()) == 1, s
        for new, prob in dist.items():
            assert 0 < prob <= 1
            assert 0 <= new < 128  # exclusion: one particle per channel
            assert mass(new) == mass(s)
            assert momentum(new) == momentum(s)
            assert n_moving(new) <= n_moving(s)


def test_moving_number_conserved_exactly_at_p0():
    for s in STATES:
        for new in collision_probabilities(s, Fraction(0)):
            assert n_moving(new) == n_moving(s)


def test_collision_probabilities_match_the_spec():
    p = Fraction(1, 5)
    third = Fraction(1, 3)
    # head-on pair, rest channel either way (Fig. 2)
    for rest in (0, 1):
        dist = collision_probabilities(bits(1, 4) | rest, p)
        assert dist == {
            bits(1, 4) | rest: third,
            bits(2, 5) | rest: third,
            bits(3, 6) | rest: third,
        }
    # 120-degree pair alone, rest free: {i+1, rest} with probability p
    assert collision_probabilities(bits(1, 3), p) == {bits(1, 3): 1 - p, bits(0, 2): p}
    assert collision_probabilities(bits(5, 1), p) == {bits(5, 1): 1 - p, bits(0, 6): p}
    # ... and unchanged when the rest channel is full
    assert collision_probabilities(bits(0, 1, 3), p) == {bits(0, 1, 3): 1}
    # symmetric triple: rotate with 1 - p, else rest + a head-on pair (Fig. 4)
    dist = collision_probabilities(bits(1, 3, 5), p)
    assert dist == {
        bits(2, 4, 6): 1 - p,
        bits(0, 1, 4): p / 3,
        bits(0, 2, 5): p / 3,
        bits(0, 3, 6): p / 3,
    }
    dist = collision_probabilities(bits(0, 2, 4, 6), p)
    assert dist == {bits(0, 1, 3, 5): 1 - p, bits(0, 2, 4, 6): p}
    # everything else unchanged, e.g. a pair at 60 degrees or four particles
    assert collision_probabilities(bits(1, 2), p) == {bits(1, 2): 1}
    assert collision_probabilities(bits(1, 2, 4, 5), p) == {bits(1, 2, 4, 5): 1}


def test_collisions_are_symmetric_under_rotation():
    def rot(s, k):
        out = s & 1
        for d in rules.moving_of(s):
            out |= 1 << rules.rotate(d, k)
        return out

    p = Fraction(2, 7)
    for s in STATES:
        dist = collision_probabilities(s, p)
        for k in range(6):
            assert collision_probabilities(rot(s, k), p) == {rot(n, k): v for n, v in dist.items()}


@pytest.mark.parametrize("g", [Fraction(0), Fraction(1, 5), Fraction(1)])
def test_gravity_conserves_mass_and_turns_only_toward_down(g):
    allowed = {0: {4}, 1: {2, 6}, 2: {3}, 3: {4}, 5: {4}, 6: {5}}
    for s in STATES:
        dist = gravity_probabilities(s, g)
        assert sum(dist.values()) == 1
        for new, prob in dist.items():
            assert mass(new) == mass(s) and 0 <= new < 128 and prob > 0
            gone = [d for d in range(7) if s >> d & 1 and not new >> d & 1]
            came = [d for d in range(7) if new >> d & 1 and not s >> d & 1]
            for d in gone:
                assert allowed[d] & set(came)
        if g == 0:
            assert dist == {s: 1}


def test_gravity_probabilities_match_the_spec():
    g = Fraction(1, 5)
    assert gravity_probabilities(bits(0), g) == {bits(0): 1 - g, bits(4): g}
    assert gravity_probabilities(bits(4), g) == {bits(4): 1}
    assert gravity_probabilities(bits(1), g) == {bits(1): 1 - g, bits(2): g / 2, bits(6): g / 2}
    # target occupied: no turn
    assert gravity_probabilities(bits(2, 3), g) == {bits(2, 3): 1 - g, bits(2, 4): g}
    d = gravity_probabilities(bits(2, 3, 4), g)
    assert d == {bits(2, 3, 4): 1}
    # competition for channel 4 is fair between 3 and 5 (no left/right bias)
    d = gravity_probabilities(bits(3, 5), g)
    assert d[bits(4, 5)] == d[bits(3, 4)] == g * (1 - g) + g * g / 2
    # 3 wanting particles: each wins with probability 1/3
    d = gravity_probabilities(bits(0, 3, 5), Fraction(1))
    assert d == {
        bits(3, 4, 5): Fraction(1, 3),
        bits(0, 4, 5): Fraction(1, 3),
        bits(0, 3, 4): Fraction(1, 3),
    }


def test_lattice_is_hexagonal_and_neighbours_are_mutual():
    from lga.model.lattice import E, cell_centre

    assert np.allclose(E[1] + E[3], E[2])
    assert np.allclose(E[2] + E[4], E[3])
    H, W = 9, 8
    for r in range(H):
        for c in range(W):
            x0, y0 = cell_centre(r, c)
            for d in MOVING:
                n = neighbour(r, c, d, H, W)
                if n is None:
                    continue
                x1, y1 = cell_centre(*n)
                assert np.allclose([x1 - x0, y1 - y0], E[d])  # unit step along e_d
                assert neighbour(*n, opposite(d), H, W) == (r, c)
    with pytest.raises(ValueError):
        neighbour_offset(0, 0)


def test_mirror_table_is_an_exclusion_safe_involution():
    table = rules.mirror_table()
    for mask in range(1, 64):
        solid = {d for d in MOVING if mask >> (d - 1) & 1}
        for i in solid:
            o = table[i, mask]
            assert o in MOVING
            # nothing can stream into channel o: the cell behind it is solid
            assert opposite(o) in solid
            if o != opposite(i):
                # the partner (the particle that would bounce into o) mirrors back into i's slot
                q = opposite(o)
                assert table[q, mask] == opposite(i)


def test_mirror_deflection_of_flat_walls():
    # vertical wall on the right: up-right becomes up-left, down-right becomes down-left
    right = frozenset({2, 3})
    assert rules.mirror_direction(2, right) == 6
    assert rules.mirror_direction(3, right) == 5
    # zig-zag floor below an odd column: diagonals reflect, straight down bounces
    floor = frozenset({3, 4, 5})
    assert rules.mirror_direction(3, floor) == 2
    assert rules.mirror_direction(5, floor) == 6
    assert rules.mirror_direction(4, floor) == 1
    # opposite walls: no normal, bounce back
    assert rules.mirror_direction(1, frozenset({1, 4})) == 4


@pytest.mark.parametrize("periodic", [(False, False), (True, False), (True, True)])
def test_vectorised_neighbours_equal_the_scalar_definition(periodic):
    from lga.model.lattice import neighbour_grid

    H, W = 7, 6
    for d in MOVING:
        rr, cc, inside = neighbour_grid(H, W, d, *periodic)
        for r in range(H):
            for c in range(W):
                n = neighbour(r, c, d, H, W, *periodic)
                assert (n is None) == (not inside[r, c])
                if n is not None:
                    assert n == (rr[r, c], cc[r, c])


def test_geometry_mirror_map_is_mirror_direction_cell_by_cell():
    """The geometry's table look-up gives, in every blocked direction of every fluid cell,
    mirror_direction of that cell's set of wall neighbours (a random rough-walled grid)."""
    from lga.model.geometry import Geometry

    rng = np.random.default_rng(5)
    solid = rng.random((23, 17)) < 0.3
    geometry = Geometry(solid=solid, fill=~solid, friction_region=np.zeros_like(solid))
    nb = geometry.wall_neighbours()
    mirror = geometry.mirror_map()
    checked = 0
    for r, c in zip(*np.nonzero(~solid), strict=True):
        walls = frozenset(d for d in MOVING if nb[d, r, c])
        for d in MOVING:
            expected = rules.mirror_direction(d, walls) if d in walls else 0
            assert mirror[d, r, c] == expected, (r, c, d)
            checked += d in walls
    assert checked > 100
