"""The static shape of a scene: walls, fill region, friction region, periodic wrap."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from lga.model.lattice import MOVING, neighbour_grid
from lga.model.rules import mirror_table


@dataclass(frozen=True, eq=False)
class Geometry:
    """Static shape of a scene.

    Attributes
    ----------
    solid : bool array, shape (H, W)
        Wall cells.
    fill : bool array, shape (H, W)
        Cells the initial particles are placed in (a subset of the fluid cells).
    friction_region : bool array, shape (H, W)
        Fluid cells that may lock by friction.
    periodic_y, periodic_x : bool
        Wrap top-bottom (rows) and left-right (columns; needs an even number of columns).

    The derived arrays are computed once per instance (``functools.cached_property``; the
    dataclass is frozen and its arrays are not to be modified).
    """

    solid: np.ndarray
    fill: np.ndarray
    friction_region: np.ndarray
    periodic_y: bool = False
    periodic_x: bool = False

    @property
    def shape(self) -> tuple[int, int]:
        return self.solid.shape

    @property
    def fluid(self) -> np.ndarray:
        return ~self.solid

    @property
    def n_fluid(self) -> int:
        return int(self.fluid.sum())

    @cached_property
    def _exits(self) -> np.ndarray:
        H, W = self.shape
        ex = np.zeros((7, H, W), dtype=bool)
        for d in MOVING:
            _, _, inside = neighbour_grid(H, W, d, self.periodic_y, self.periodic_x)
            ex[d] = self.fluid & ~inside
        return ex

    @cached_property
    def _wall_neighbours(self) -> np.ndarray:
        H, W = self.shape
        nb = np.zeros((7, H, W), dtype=bool)
        for d in MOVING:
            rr, cc, inside = neighbour_grid(H, W, d, self.periodic_y, self.periodic_x)
            nb[d] = inside & self.solid[rr, cc]
        return nb

    @cached_property
    def _mirror(self) -> np.ndarray:
        nb = self.wall_neighbours()
        mask = np.zeros(self.shape, dtype=np.int64)  # bit d - 1: the neighbour in d is a wall
        for d in MOVING:
            mask |= nb[d].astype(np.int64) << (d - 1)
        table = mirror_table()
        out = np.zeros((7, *self.shape), dtype=np.int8)
        for d in MOVING:
            blocked = self.fluid & nb[d]
            out[d][blocked] = table[d, mask[blocked]]
        return out

    def exit_directions(self) -> np.ndarray:
        """bool (7, H, W): ``[d, r, c]`` is set when fluid cell (r, c) opens off the grid in ``d``."""
        return self._exits

    def outlet_cells(self) -> np.ndarray:
        """bool (H, W): fluid cells from which a particle can leave the system."""
        return self.exit_directions().any(axis=0)

    def wall_neighbours(self) -> np.ndarray:
        """bool (7, H, W): ``[d, r, c]`` is set when the neighbour of (r, c) in ``d`` is a wall."""
        return self._wall_neighbours

    def mirror_map(self) -> np.ndarray:
        """int8 (7, H, W): direction after mirror deflection of a particle blocked by a wall.

        Entries equal ``opposite(d)`` where the mirror degenerates to bounce-back, 0 where
        direction ``d`` is not blocked by a wall.
        """
        return self._mirror
