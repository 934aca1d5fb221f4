"""Pictures of byte grids: a raster with the hexagonal offset, and GIF animations."""

from __future__ import annotations

import numpy as np

from lga.model.lattice import SOLID_BIT, occupancy

#: colours: empty, 1..7 particles (light to dark blue), wall, locked cell
_EMPTY = (255, 255, 255)
_WALL = (90, 90, 90)
_LOCKED = (200, 40, 40)


def _palette() -> np.ndarray:
    pal = np.zeros((10, 3), dtype=np.uint8)
    pal[0] = _EMPTY
    for n in range(1, 8):
        t = (n - 1) / 6
        pal[n] = (int(170 - 150 * t), int(200 - 150 * t), int(255 - 120 * t))
    pal[8] = _WALL
    pal[9] = _LOCKED
    return pal


PALETTE = _palette()


#: raster codes besides the particle count 0..7
WALL_CODE, LOCKED_CODE, PAD_CODE = 8, 9, -1


def raster_codes(cells: np.ndarray, locked: np.ndarray | None = None) -> np.ndarray:
    """uint8 (H, W) byte grid -> int (2H+1, W) codes with odd columns half a cell lower.

    Each cell covers two raster rows, so the offset of odd columns is one raster row. Codes:
    the number of particles 0..7, ``WALL_CODE`` (solid and not locked), ``LOCKED_CODE``;
    ``PAD_CODE`` where no cell is (the half row above or below a column).
    """
    H, W = cells.shape
    idx = occupancy(cells)
    solid = (cells >> SOLID_BIT) & 1 == 1
    if locked is not None:
        idx = np.where(locked, LOCKED_CODE, idx)
        solid = solid & ~locked
    idx = np.where(solid, WALL_CODE, idx)
    img = np.full((2 * H + 1, W), PAD_CODE, dtype=np.int64)
    for off in (0, 1):
        cols = slice(off, None, 2)
        img[off : off + 2 * H : 2, cols] = idx[:, cols]
        img[off + 1 : off + 1 + 2 * H : 2, cols] = idx[:, cols]
    return img


def raster(cells: np.ndarray, locked: np.ndarray | None = None) -> np.ndarray:
    """RGB image (2H+1, W, 3) of a byte grid: walls grey, locked cells red, otherwise the
    colour darkens with the number of particles (see :func:`raster_codes`)."""
    codes = raster_codes(cells, locked)
    return PALETTE[np.where(codes == PAD_CODE, 0, codes)]


def write_gif(frames: list[np.ndarray], path, fps: float = 10.0, scale: int = 3) -> None:
    """Write RGB frames as an animated GIF (atomically)."""
    from PIL import Image

    from lga.io import atomic_path

    images = [
        Image.fromarray(f).resize((f.shape[1] * scale * 2, f.shape[0] * scale), Image.NEAREST)
        for f in frames
    ]
    with atomic_path(path) as tmp:
        images[0].save(
            tmp,
            format="GIF",
            save_all=True,
            append_images=images[1:],
            duration=int(1000 / fps),
            loop=0,
        )
