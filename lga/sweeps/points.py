"""Sweep points: their names, the canonical text of their values, and each output's file.

A point's name, its folder and its values' text on the ``lga run`` command line are computed
here and nowhere else; the workflow, the batch runner and the adaptive rounds all name points
through this module. It imports nothing from lga but the errors, and nothing that simulates.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from lga.errors import SweepError

SINGLE_POINT = "base"  # point name of a sweep without axes
NAME_PATTERN = "[A-Za-z][A-Za-z0-9_]*"  # sweep names (results/sweeps/NAME/...)

# File each sweep output kind writes in its point's folder, and the `lga run` option writing it.
OUTPUT_FILES = {
    "trace": "trace.parquet",
    "summary": "summary.parquet",
    "snapshots": "snapshots.npz",
    "entropy": "entropy.parquet",
    "spacetime": "spacetime.parquet",
    "avalanches": "avalanches.parquet",
}
OUTPUT_FLAGS = {
    "trace": "--out",
    "summary": "--summary",
    "snapshots": "--snapshots",
    "entropy": "--entropy",
    "spacetime": "--spacetime",
    "avalanches": "--avalanches",
}


def format_value(value: Any) -> str:
    """Canonical text of a parameter value, used both in paths and on the command line.

    Numbers that are equal print the same (0.1, 0.10 -> ``0.1``; 1, 1.0 -> ``1``), so a point's
    path depends only on its values, not on how the YAML spells them. Flags print ``true`` and
    ``false``; text prints as it is.
    """
    if isinstance(value, bool | np.bool_):
        return "true" if value else "false"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        return format(float(value) + 0.0, ".12g")
    return str(value)


def point_name(values: Mapping[str, Any]) -> str:
    """``key=value`` pairs sorted by key and joined by ``_``; ``base`` for no values."""
    return "_".join(f"{key}={format_value(values[key])}" for key in sorted(values)) or SINGLE_POINT


def expand_points(axes: Mapping[str, Sequence[Any]]) -> dict[str, dict[str, str]]:
    """Mapping point name -> ``{axis: canonical text}`` over the product of the axes.

    Axes are taken in sorted order, each in its listed value order (the first point is the
    first value of every axis). A sweep without axes has the single point ``base``. Raises
    :class:`SweepError` when two values of an axis print the same (``0.1`` and ``0.10``).
    """
    keys = sorted(axes)
    # each value's text and `key=text` once per axis, not once per point (point_name's result)
    texts = [[(t, f"{key}={t}") for t in map(format_value, axes[key])] for key in keys]
    points: dict[str, dict[str, str]] = {}
    for combo in itertools.product(*texts):
        name = "_".join(pair for _, pair in combo) or SINGLE_POINT
        if name in points:
            raise SweepError(f"two axis values give the same point '{name}'")
        points[name] = {key: text for key, (text, _) in zip(keys, combo, strict=True)}
    return points


def seed_range(seeds: int) -> str:
    """``lga run --seeds`` text for replicates 0 .. seeds-1."""
    return "0" if seeds == 1 else f"0-{seeds - 1}"
