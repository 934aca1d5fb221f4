"""Run one scene point and write its files: the one path of ``lga run``, ``lga batch`` (both its
ways) and the adaptive rounds (:mod:`lga.sweeps.adapt.driver`).

A point's options come from the outputs asked for (:meth:`lga.options.RunOptions.from_outputs`);
:func:`run_point` runs it (:func:`lga.sim.run_scene`: every check, then the simulation) and
writes each output kind's file (:func:`lga.io.write_result`, atomically); :func:`report_lines`
are the lines ``lga run`` prints for it.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Mapping
from pathlib import Path

from lga import io
from lga.errors import ParameterError
from lga.options import RunOptions
from lga.sim import Result, run_scene
from lga.sweeps.points import OUTPUT_FILES


def output_paths(folder: str | Path, outputs: Iterable[str]) -> dict[str, Path]:
    """Output kind -> its file in a point's ``folder`` (:data:`lga.sweeps.points.OUTPUT_FILES`)."""
    return {kind: Path(folder) / OUTPUT_FILES[kind] for kind in outputs}


def write_outputs(res: Result, paths: Mapping[str, str | Path]) -> None:
    """Write a :class:`lga.sim.Result` as ``lga run`` does (:func:`lga.io.write_result`)."""
    io.write_result(res, paths)


def report_lines(res: Result, wall: float) -> list[str]:
    """The lines ``lga run`` prints for a result: one per seed, then the totals."""
    s = res.summary()
    lines = [
        f"{res.scene} seed {seed}: {s['initial_particles'][j]} particles, "
        f"{s['exits'][j]} exited, {s['final_particles'][j]} remain "
        f"(flow {s['flow_rate'][j]:.4f}/step), "
        f"last exit {s['last_exit_step'][j]}, stopped at {s['stop_step'][j]}, "
        f"jammed {bool(s['jammed'][j])}"
        for j, seed in enumerate(res.seeds)
    ]
    H, W = res.params["H"], res.params["W"]
    simulated = int(s["stop_step"].sum())
    lines.append(
        f"{len(res.seeds)} runs in {wall:.2f} s "
        f"({H * W * simulated / max(wall, 1e-9) / 1e6:.0f} M site updates/s)"
    )
    return lines


def run_point(
    scene: str,
    params: dict[str, str],
    options: RunOptions,
    paths: Mapping[str, str | Path],
    *,
    point: str | None = None,
) -> tuple[Result, float]:
    """Run the replicas of one point of ``scene`` and write its files; returns the result and
    the wall time of the run (seconds, without the writing).

    ``paths``: output kind -> file (:func:`output_paths` for a point's folder). A
    :class:`ParameterError` (a parameter, an option, the memory) comes before anything is
    simulated or written; with ``point`` its message starts with ``point POINT:``.
    """
    t0 = time.perf_counter()
    try:
        res = run_scene(scene, params, options)
    except ParameterError as err:
        if point is None:
            raise
        raise ParameterError(f"point {point}: {err}") from None
    wall = time.perf_counter() - t0
    write_outputs(res, paths)
    return res, wall
