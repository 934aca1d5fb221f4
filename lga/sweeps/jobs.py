"""Simulation jobs of a sweep: how many points one job runs, which points, and the chunk manifests.

* :func:`points_per_job`, :func:`chunks`: how many points one simulation job runs (the key
  ``points_per_job``, or chosen from the work of a point) and the points of each job;
* :func:`manifest_chunks`, :func:`point_key`: the chunks of a sweep run with manifests (key
  ``manifests``: large sweeps), points assigned by a hash of their names, and the key under
  which a point's files were written.

The functions take a checked sweep (:class:`lga.sweeps.spec.Sweep`, which checks its rule names
through this module, so this module names the fields it reads in :class:`SweepWork` instead of
importing it). Nothing here simulates or imports more than the standard library and :mod:`lga.errors`.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from typing import Any, Protocol

from lga.errors import SweepError

# Automatic chunking (sweep key `points_per_job: auto`): a job starts one process (about a
# second: Python, NumPy, Numba, loading the kernel from its cache), so it should carry at least
# JOB_SECONDS of simulation, estimated from steps x seeds x cells at SITE_RATE site updates per
# second (one core, the jam scene with every rule, docs/performance.md; early stops make the
# estimate an upper bound) plus POINT_SECONDS per point (building the scene, writing its files).
# A sweep is split into at least MIN_JOBS jobs when it has that many points, so that small
# sweeps still use every core.
JOB_SECONDS = 10.0
SITE_RATE = 1.0e9
POINT_SECONDS = 0.02
MIN_JOBS = 4

# Sweeps of more points than this declare one manifest per chunk job instead of every point's
# files (key `manifests: auto`, manifest_chunks): Snakemake's cost is per declared file.
MANIFEST_POINTS = 2000

# Most simulation jobs a sweep may have: Snakemake's dry run costs about 1.7 ms and 20 kB per
# job (a 100,000-point sweep at `points_per_job: 1`, 69,769 chunk jobs: 123 s and 1.5 GB). A
# number `points_per_job` that makes more is refused (check_jobs); `auto` puts more points in a
# job instead. At least MANIFEST_POINTS, so that one point per job stays possible for every
# sweep that declares its points' files.
MAX_JOBS = 2048


class SweepWork(Protocol):
    """The fields of a :class:`lga.sweeps.spec.Sweep` that its jobs depend on."""

    points: Mapping[str, Mapping[str, str]]
    steps: int
    seeds: int
    cells: int
    job_points: int | str
    manifests: bool | str


def point_seconds(sweep: SweepWork) -> float:
    """Estimated wall time of one point of ``sweep`` in a running process (seconds)."""
    return sweep.steps * sweep.seeds * sweep.cells / SITE_RATE + POINT_SECONDS


def points_per_job(sweep: SweepWork) -> int:
    """Points one simulation job of ``sweep`` runs: the key ``points_per_job`` (at most the
    number of points), or for ``auto`` enough points for about :data:`JOB_SECONDS` of
    simulation, with at least :data:`MIN_JOBS` jobs when the sweep has that many points."""
    n = len(sweep.points)
    if sweep.job_points != "auto":
        return max(1, min(int(sweep.job_points), n))
    return max(job_size(n, point_seconds(sweep)), -(-n // MAX_JOBS))


def check_jobs(sweep: SweepWork) -> None:
    """Refuse a number ``points_per_job`` that gives ``sweep`` more than :data:`MAX_JOBS`
    simulation jobs, naming the key, the count and the smallest number allowed
    (:class:`lga.errors.SweepError`)."""
    n = len(sweep.points)
    if sweep.job_points == "auto" or n <= MAX_JOBS:
        return
    jobs = -(-n // points_per_job(sweep))
    if jobs > MAX_JOBS:
        raise SweepError(
            f"key 'points_per_job': {sweep.job_points} makes {jobs:,} simulation jobs for "
            f"{n:,} points, more than the {MAX_JOBS:,} a sweep may have (each costs the dry "
            f"run time and memory); use at least {-(-n // MAX_JOBS):,}, or auto"
        )


def job_size(n_points: int, seconds_per_point: float) -> int:
    """Points per job for about :data:`JOB_SECONDS` of work a job, with at least
    :data:`MIN_JOBS` jobs when there are that many points."""
    size = max(1, int(JOB_SECONDS // seconds_per_point))
    return max(1, min(size, -(-n_points // MIN_JOBS)))


def chunk_slices(n_points: int, size: int) -> list[tuple[int, int]]:
    """``(start, stop)`` of each job's points in the expansion order: consecutive blocks of
    ``size`` points, the last one possibly shorter."""
    return [(start, min(start + size, n_points)) for start in range(0, n_points, size)]


def chunks(sweep: SweepWork) -> list[list[str]]:
    """The point names of each simulation job of ``sweep``, in point order (one list per job).

    Blocks of :func:`points_per_job` consecutive points of :attr:`Sweep.points`, so the same
    sweep always gives the same jobs. Adding values to an axis can change which points share a
    job; only the jobs whose points changed run again.
    """
    names = list(sweep.points)
    return [names[a:b] for a, b in chunk_slices(len(names), points_per_job(sweep))]


def wants_manifests(sweep: SweepWork) -> bool:
    """Whether the key ``manifests`` asks for chunk manifests: ``true``, or ``auto`` with more
    than :data:`MANIFEST_POINTS` points (the workflow also needs that no rule reads the
    sweep's per-point files, workflow/rules/common.smk)."""
    if sweep.manifests == "auto":
        return len(sweep.points) > MANIFEST_POINTS
    return bool(sweep.manifests)


def chunk_index(point: str, count: int) -> int:
    """The chunk (0 .. count-1) of a point: a hash of its name, so a point stays in its chunk
    whatever other points the sweep gains or loses (while the number of chunks stays)."""
    digest = hashlib.blake2b(point.encode(), digest_size=8).digest()
    return int.from_bytes(digest, "big") % count


def manifest_chunks(sweep: SweepWork) -> dict[str, list[str]]:
    """Chunk name (``chunkI``) -> point names, in point order, of a sweep run with manifests.

    Each point goes to chunk :func:`chunk_index` of ``count`` chunks, ``count`` a power of
    two, so that it changes only when the sweep about doubles or halves: with a number
    ``points_per_job`` the one at or above points / ``points_per_job`` (a chunk holds about
    half to all of that many points), with ``auto`` the one at or below (about one to two
    times the points of :data:`JOB_SECONDS` of simulation, at least :data:`MIN_JOBS` chunks).
    A changed or added point changes only its own chunk. Empty chunks are left out.
    """
    names = list(sweep.points)
    jobs = -(-len(names) // points_per_job(sweep))
    ceiling = 1 << (jobs - 1).bit_length()
    count = ceiling if sweep.job_points != "auto" or ceiling == jobs else ceiling // 2
    out: dict[int, list[str]] = {}
    for name in names:
        out.setdefault(chunk_index(name, count), []).append(name)
    return {f"chunk{i}": out[i] for i in sorted(out)}


def point_key(spec: Mapping[str, Any]) -> str:
    """Digest (SHA-256, hex) of a point's run as a mapping: scene, parameters as text, seeds,
    steps, master seed, run options of its outputs and the model (package version and scene
    defaults; :func:`lga.sweeps.batch.run_chunk` builds it). A chunk job skips a point whose files
    were written under the same key."""
    text = json.dumps(spec, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()
