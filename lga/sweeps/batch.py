"""Run several points of a sweep in one process: ``lga batch``.

A sweep point run through ``lga run`` costs a process start (Python, NumPy, Numba, the kernel
loaded from its cache: about a second), which is more than the simulation of a small point. The
workflow therefore gives one job a *chunk* of consecutive points (``lga.sweeps.jobs.chunks``)
and runs them here, one after the other, in one process (:func:`lga.sweeps.runner.run_point`). Each point gets exactly the files ``lga run``
would write for it (same columns, values and metadata), each written atomically (under a
temporary name, renamed when complete), in ``ROOT/POINT/``, and its own log
``LOG_DIR/POINT.log`` with the lines ``lga run`` prints::

    lga batch jam --set g=0.2 --set p=0.1 --axes '{"density": ["0.1", "0.2"]}' \\
        --slice 0:2 --seeds 0-29 --steps 5000 --outputs summary,trace --record-every 10 \\
        --root results/sweeps/jam_density --log-dir results/logs/simulate/jam_density

The points are the product of ``--axes`` expanded by :func:`lga.sweeps.points.expand_points`, so
their names are the workflow's; ``--slice START:STOP`` picks a chunk of them (default: all).
``--skip-complete`` leaves out a point whose every output file already exists (a file with its
final name is complete, since it was renamed only after it was written): a killed batch, rerun
with it, does only the points it had not finished. The workflow does not pass it to the chunk
jobs that declare every file of their points, because Snakemake removes a job's outputs before
it runs the job; there a killed chunk reruns whole.

A large sweep's chunk job (sweep key ``manifests``) declares only its manifest and runs through
:func:`run_chunk` (``workflow/scripts/simulate_chunk.py``): beside its files each point gets a
record ``POINT/point.json`` (its parameter key, :func:`lga.sweeps.jobs.point_key`, and the
SHA-256 of every file), written last and atomically, so a point with a record is complete. A rerun of
the chunk (its points or their parameters changed, or it was killed) skips every point whose
record has the same key and whose files still have the recorded checksums, and simulates the
others; the manifest ``chunks/chunkI.json`` (every point's record) is written last.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

from lga import io
from lga.errors import ParameterError, SweepError
from lga.model.scenes import SCENES, get_scene
from lga.options import RunOptions, parse_seeds, parse_sets
from lga.sweeps.jobs import point_key
from lga.sweeps.points import OUTPUT_FILES, expand_points
from lga.sweeps.runner import output_paths, report_lines, run_point

#: a point's record in its folder (chunk jobs with manifests)
RECORD = "point.json"


def parse_slice(text: str | None, n: int) -> tuple[int, int]:
    if text is None:
        return 0, n
    try:
        a, b = (int(part) for part in text.split(":"))
    except ValueError:
        raise ParameterError(f"slice={text!r}: must be START:STOP, e.g. 0:10") from None
    if not 0 <= a < b <= n:
        raise ParameterError(f"slice={text!r}: must satisfy 0 <= START < STOP <= {n}")
    return a, b


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="lga batch", description="Run sweep points.")
    ap.add_argument("scene", help=f"one of {', '.join(SCENES)}")
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="scene parameter held fixed (repeatable)",
    )
    ap.add_argument("--axes", default="{}", help="JSON mapping axis -> list of values (text)")
    ap.add_argument("--slice", help="START:STOP of the expanded points (default: all)")
    ap.add_argument("--outputs", default="summary", help=f"comma list of {', '.join(OUTPUT_FILES)}")
    ap.add_argument("--root", required=True, help="folder of the point folders")
    ap.add_argument("--log-dir", help="one log POINT.log per point (default: stdout only)")
    ap.add_argument(
        "--skip-complete", action="store_true", help="skip a point whose output files all exist"
    )
    ap.add_argument("--seeds", default="0")
    ap.add_argument("--steps", type=int)
    ap.add_argument("--master-seed", type=int, default=0)
    ap.add_argument("--precision-bits", type=int, default=16)
    ap.add_argument("--record-every", type=int, default=1)
    ap.add_argument("--quiet-steps", type=int, default=500)
    ap.add_argument("--every", type=int, default=100, help="snapshot interval")
    ap.add_argument("--threads", type=int, default=1)
    return ap


def run(args) -> int:
    scene = get_scene(args.scene)
    fixed = parse_sets(args.set)
    try:
        axes = json.loads(args.axes)
    except json.JSONDecodeError as err:
        raise ParameterError(f"axes: not JSON ({err})") from None
    if not isinstance(axes, dict) or not all(
        isinstance(values, list) and values for values in axes.values()
    ):
        raise ParameterError("axes: must be a JSON mapping axis -> non-empty list of values")
    outputs = [kind for kind in args.outputs.split(",") if kind]
    unknown = [kind for kind in outputs if kind not in OUTPUT_FILES]
    if unknown or not outputs:
        raise ParameterError(
            f"outputs={args.outputs!r}: must be a comma list of {', '.join(OUTPUT_FILES)}"
        )
    seeds = parse_seeds(args.seeds)
    if "snapshots" in outputs and args.every < 1:
        raise ParameterError(f"every={args.every}: must be int in [1, inf] with snapshots")
    if "trace" in outputs and args.record_every < 1:
        raise ParameterError(f"record_every={args.record_every}: must be int in [1, inf]")
    both = sorted(set(fixed) & set(axes))
    if both:
        raise ParameterError(f"--set {both[0]}: also an axis in --axes; give it once")
    try:
        points = list(expand_points(axes).items())
    except SweepError as err:
        raise ParameterError(f"axes: {err}; list each value of an axis once") from None
    start, stop = parse_slice(args.slice, len(points))
    root = Path(args.root)
    log_dir = Path(args.log_dir) if args.log_dir else None
    t_all = time.perf_counter()
    done = skipped = 0
    for name, values in points[start:stop]:
        paths = output_paths(root / name, outputs)
        if args.skip_complete and all(path.exists() for path in paths.values()):
            skipped += 1
            continue
        opts = RunOptions.from_outputs(
            outputs,
            steps=args.steps if args.steps is not None else scene.steps,
            seeds=list(seeds),
            master_seed=args.master_seed,
            precision_bits=args.precision_bits,
            record_every=args.record_every,
            snapshot_every=args.every,
            quiet_steps=args.quiet_steps,
            threads=args.threads,
        )
        res, wall = run_point(args.scene, {**fixed, **values}, opts, paths, point=name)
        text = "\n".join(report_lines(res, wall)) + "\n"
        if log_dir is not None:
            log_dir.mkdir(parents=True, exist_ok=True)
            (log_dir / f"{name}.log").write_text(text)
        sys.stdout.write(f"{name}\n{text}")
        done += 1
    wall = time.perf_counter() - t_all
    print(f"{done} points run, {skipped} skipped (complete) in {wall:.2f} s", file=sys.stderr)
    return 0


def file_digest(path: Path) -> str:
    """SHA-256 (hex) of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def point_record(folder: Path, key: str, files: Sequence[str]) -> dict | None:
    """The record of a point in ``folder`` if it is complete under ``key``: a readable
    ``point.json`` with that key and exactly ``files``, each present with the recorded
    SHA-256; else None (the point is to be simulated)."""
    try:
        record = json.loads((folder / RECORD).read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(record, dict) or record.get("key") != key:
        return None
    recorded = record.get("files")
    if not isinstance(recorded, dict) or sorted(recorded) != sorted(files):
        return None
    for name in files:
        try:
            if file_digest(folder / name) != recorded[name]:
                return None
        except OSError:
            return None
    return record


def write_json(path: Path, data) -> None:
    """``data`` as JSON at ``path``, atomically (:func:`lga.io.atomic_path`)."""
    with io.atomic_path(path) as tmp:
        Path(tmp).write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")


def run_chunk(
    *,
    scene: str,
    fixed: Mapping[str, str],
    points: Sequence[tuple[str, Mapping[str, str]]],
    outputs: Sequence[str],
    seeds: int,
    steps: int,
    master_seed: int,
    precision_bits: int,
    record_every: int,
    snapshot_every: int,
    quiet_steps: int,
    model: str,
    root: str | os.PathLike,
    manifest: str | os.PathLike,
    sweep: str = "",
    threads: int = 1,
    out=None,
) -> tuple[int, int]:
    """Run the points of one chunk of a sweep with manifests; returns (run, skipped).

    ``points``: (name, {axis: text}) of each point; ``fixed``: the sweep's ``set`` as text;
    the files go to ``root/NAME/`` as :func:`run` writes them. A point whose record
    (:func:`point_record`) matches its key is skipped; any other point's record is removed,
    the point simulated, its files written, then its record. The manifest (sweep, chunk, and
    each point's record, in the order given) is written at ``manifest`` last, atomically.
    """
    out = out or sys.stdout
    root = Path(root)
    files = [OUTPUT_FILES[kind] for kind in outputs]
    record_every = record_every if "trace" in outputs else 0
    snapshot_every = snapshot_every if "snapshots" in outputs else 0
    records = {}
    done = skipped = 0
    t_all = time.perf_counter()
    for name, values in points:
        params = {**fixed, **values}
        spec = {"scene": scene, "params": params, "seeds": int(seeds), "steps": int(steps),
                "master_seed": int(master_seed), "precision_bits": int(precision_bits),
                "record_every": int(record_every), "snapshot_every": int(snapshot_every),
                "quiet_steps": int(quiet_steps), "outputs": sorted(outputs),
                "model": model}  # fmt: skip
        key = point_key(spec)
        folder = root / name
        record = point_record(folder, key, files)
        if record is not None:
            records[name] = record
            skipped += 1
            continue
        (folder / RECORD).unlink(missing_ok=True)
        opts = RunOptions.from_outputs(
            outputs,
            steps=int(steps),
            seeds=list(range(int(seeds))),
            master_seed=int(master_seed),
            precision_bits=int(precision_bits),
            record_every=record_every,
            snapshot_every=snapshot_every,
            quiet_steps=int(quiet_steps),
            threads=threads,
        )
        res, wall = run_point(scene, params, opts, output_paths(folder, outputs), point=name)
        record = {"key": key, "files": {f: file_digest(folder / f) for f in files}}
        write_json(folder / RECORD, record)
        records[name] = record
        out.write(f"{name}\n" + "\n".join(report_lines(res, wall)) + "\n")
        done += 1
    chunk = Path(manifest).stem
    write_json(Path(manifest), {"sweep": sweep, "chunk": chunk, "points": records})
    wall = time.perf_counter() - t_all
    out.write(f"{done} points run, {skipped} skipped (complete, same parameters) in {wall:.2f} s\n")
    return done, skipped


def read_manifests(paths: Sequence[str | os.PathLike]) -> dict[str, dict]:
    """Point name -> record over the manifests ``paths`` (:func:`run_chunk`); a point listed
    twice is an error naming both manifests."""
    records: dict[str, dict] = {}
    where: dict[str, str] = {}
    for path in paths:
        data = json.loads(Path(path).read_text())
        for name, record in data["points"].items():
            if name in records:
                raise ValueError(f"point {name} is in both {where[name]} and {path}")
            records[name] = record
            where[name] = os.fspath(path)
    return records


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    mark = io.written()
    try:
        return run(args)
    except (ParameterError, FileNotFoundError) as err:
        print(f"lga batch: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        # Ctrl-C: the points written so far are removed (the workflow reruns the chunk whole),
        # unless --skip-complete is to resume from them
        if not args.skip_complete:
            io.remove_written(mark)
        print("lga batch: interrupted", file=sys.stderr)
        return 130
