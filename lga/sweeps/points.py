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


class PointFileError(ValueError):
    """A per-point or per-run file whose metadata stand for another point (another scene,
    parameter value, seeds, steps or master seed): a file copied or left from another run.
    The message is one line naming the file, the first value that differs and the way out."""


def _seeds_text(seeds: Any) -> str:
    """``0-9`` for a run of consecutive seeds, else the list."""
    if not isinstance(seeds, list | tuple) or not seeds:
        return repr(seeds)
    seeds = list(seeds)
    if all(isinstance(s, int) for s in seeds) and seeds == list(range(seeds[0], seeds[-1] + 1)):
        return str(seeds[0]) if len(seeds) == 1 else f"{seeds[0]}-{seeds[-1]}"
    return ",".join(map(str, seeds))


def meta_mismatch(
    meta: Mapping[str, Any],
    *,
    scene: str,
    params: Mapping[str, str],
    seeds: Sequence[int],
    steps: int,
    master_seed: int,
) -> tuple[str, str, str] | None:
    """The first value in which a file's metadata (``scene``, ``params``, ``seeds``,
    ``steps``, ``master_seed`` as :func:`lga.io.write_result` writes them) differ from what
    its point stands for: ``(name, text in the file, text for the point)``, or ``None``.

    ``params`` are the parameters the point fixes (the sweep's ``set`` and the point's axis
    values) as canonical text; the file's resolved values are compared through
    :func:`format_value`, so ``0.1`` and ``0.10`` are one value."""
    if not isinstance(meta, Mapping) or not meta:
        return ("metadata", "missing", "a file of lga run")
    if meta.get("scene") != scene:
        return ("scene", str(meta.get("scene", "missing")), scene)
    got = meta.get("params")
    got = got if isinstance(got, Mapping) else {}
    for key, text in params.items():
        if key not in got:
            return (key, "missing", text)
        value = format_value(got[key])
        if value != text:
            return (key, value, text)
    want = [int(s) for s in seeds]
    if list(meta.get("seeds", [])) != want:
        return ("seeds", _seeds_text(meta.get("seeds", "missing")), _seeds_text(want))
    for key, value in (("steps", steps), ("master_seed", master_seed)):
        if meta.get(key) != int(value):
            return (key, str(meta.get(key, "missing")), str(int(value)))
    return None


def check_point_meta(path: Any, meta: Mapping[str, Any], **expected: Any) -> None:
    """Raise :class:`PointFileError` when the metadata ``meta`` of the file ``path`` stand
    for another point than ``expected`` (the keyword arguments of :func:`meta_mismatch`):
    ``PATH: density is 0.3 in the file, 0.1 for this point; delete it and rerun``."""
    found = meta_mismatch(meta, **expected)
    if found is not None and found[0] == "metadata":
        raise PointFileError(
            f"{path}: has no run metadata (not a file of lga run), so it cannot stand for this "
            "point; delete it and rerun"
        )
    if found is not None:
        name, there, here = found
        raise PointFileError(
            f"{path}: {name} is {there} in the file, {here} for this point; delete it and rerun"
        )


def sweep_expectation(sweep: Any, master_seed: int) -> dict[str, Any]:
    """What the points of a sweep (a :class:`lga.sweeps.spec.Sweep`) stand for, as the
    workflow's rules pass it to the scripts that read per-point files (param ``expect``):
    scene, fixed parameters, every point's axis values (the sweep's own mapping, not a copy,
    so that a large sweep's dry run pays nothing for it), seeds, steps and the master seed."""
    return {
        "scene": sweep.scene,
        "fixed": sweep.fixed,
        "points": sweep.points,
        "seeds": sweep.seeds,
        "steps": sweep.steps,
        "master_seed": int(master_seed),
    }


def expected_meta(expect: Mapping[str, Any], point: str) -> dict[str, Any]:
    """The keyword arguments of :func:`check_point_meta` for ``point`` of a sweep described by
    ``expect``: ``scene``, ``fixed`` (``set`` as text), ``points`` (point -> {axis: text}),
    ``seeds`` (a count), ``steps``, ``master_seed`` (:func:`sweep_expectation`)."""
    return {
        "scene": expect["scene"],
        "params": {**expect["fixed"], **expect["points"][point]},
        "seeds": range(int(expect["seeds"])),
        "steps": int(expect["steps"]),
        "master_seed": int(expect["master_seed"]),
    }
