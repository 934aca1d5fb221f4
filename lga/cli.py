"""The ``lga`` command line: ``lga scenes``, ``lga run``, ``lga animate``, and the workflow's
``lga batch`` (:mod:`lga.sweeps.batch`) and ``lga adapt drive`` (:mod:`lga.sweeps.adapt.driver`).

Bad input exits with status 2 and one line on stderr naming the key and the allowed range.
The engine (Numba) and the file writers (PyArrow) are imported by the commands that need them,
so that ``lga scenes`` and ``lga --help`` start fast.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

from lga import __version__
from lga.errors import ParameterError
from lga.model.scenes import SCENES, get_scene
from lga.options import DEFAULT_BITS, RunOptions, check_option, parse_seeds, parse_sets
from lga.progress import ProgressBar
from lga.render import raster, write_gif
from lga.sweeps.points import OUTPUT_FLAGS

#: default snapshot interval, as a sweep file's `snapshot_every`
DEFAULT_SNAPSHOT_EVERY = 100
#: the output options of `lga run` (``out`` ... as named in messages) -> the output kind each
#: writes (lga.sweeps.points.OUTPUT_FLAGS: ``--out`` writes the trace)
RUN_OUTPUTS = {flag.removeprefix("--"): kind for kind, flag in OUTPUT_FLAGS.items()}
#: a GIF stores each frame's duration as a 16-bit count of 1/100 s (1 to 65,535 of them): up to
#: 100 frames a second, and down to 100/65,535 = 0.0015; the lower bound is 0.002 (500 s a frame)
FPS_LOW, FPS_HIGH = 0.002, 100.0
FPS_RANGE = "[0.002, 100]"
SCALE_RANGE = "[1, 16]"


class UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, no usage dump
        raise UsageError(message)


def _parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="lga", description="Hexagonal lattice-gas automaton for granular flow.")
    ap.add_argument("--version", action="version", version=f"lga {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    sc = sub.add_parser("scenes", help="list scenes and their parameters")
    sc.add_argument("--json", action="store_true", help="machine-readable output")

    run = sub.add_parser("run", help="run replicas of one scene point")
    run.add_argument("scene", help=f"one of {', '.join(SCENES)}")
    run.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scene parameter (repeatable)",
    )
    run.add_argument("--seeds", default="0", help="replicates, e.g. 0-29 or 0,3,7")
    # integers are read as text and checked by name and range in cmd_run (lga.options.OPTION_RANGES)
    run.add_argument("--steps", help="steps per run (default: the scene's)")
    run.add_argument("--master-seed", default="0")
    run.add_argument(
        "--precision-bits",
        default=str(DEFAULT_BITS),
        help="random bits per probability (realised as t / 2**bits)",
    )
    run.add_argument("--record-every", default="1", help="trace interval (default 1)")
    run.add_argument(
        "--quiet-steps",
        default="500",
        help="a run is jammed when no particle left in its last N steps",
    )
    run.add_argument("--threads", default="1")
    run.add_argument("--out", help="trace Parquet file")
    run.add_argument("--summary", help="per-seed summary Parquet file")
    run.add_argument("--snapshots", help="snapshot .npz file")
    run.add_argument(
        "--snapshot-every",
        "--every",
        dest="snapshot_every",
        default=str(DEFAULT_SNAPSHOT_EVERY),
        help=f"snapshot interval (default {DEFAULT_SNAPSHOT_EVERY}; "
        "--every is a deprecated spelling)",
    )
    run.add_argument("--entropy", help="ensemble entropy Parquet file (Fig. 7)")
    run.add_argument("--spacetime", help="row density per step Parquet file (Fig. 11)")
    run.add_argument(
        "--avalanches", help="clogs and avalanche sizes Parquet file (needs --set recirculate=true)"
    )
    run.add_argument("--no-progress", action="store_true", help="never draw a progress bar")

    an = sub.add_parser("animate", help="turn a snapshot file into a GIF")
    an.add_argument("snapshots")
    an.add_argument("--out", required=True)
    an.add_argument("--seed", help="replicate to show (default: the first)")
    an.add_argument("--fps", default="10", help=f"frames per second, in {FPS_RANGE}")
    an.add_argument("--scale", default="3", help=f"pixels per cell, int in {SCALE_RANGE}")

    # parsed by their own modules (main hands them the rest of the command line)
    sub.add_parser(
        "batch", add_help=False, help="run sweep points in one process (lga batch --help)"
    )
    sub.add_parser(
        "adapt", add_help=False, help="run an adaptive sweep's rounds (lga adapt drive --help)"
    )
    return ap


def cmd_scenes(args) -> int:
    rows = {}
    for name, scene in SCENES.items():
        rows[name] = {
            "description": scene.description,
            "steps": scene.steps,
            "params": {
                p.name: {
                    "type": p.kind.__name__,
                    "default": p.default,
                    "allowed": p.allowed(),
                    "help": p.help,
                }
                for p in scene.params
            },
        }
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    for name, info in rows.items():
        print(f"{name}: {info['description']} (default steps {info['steps']})")
        for pname, p in info["params"].items():
            print(f"  {pname:<16} {p['default']!s:<8} {p['allowed']:<22} {p['help']}")
    return 0


def check_outputs(paths: dict[str, str | None]) -> None:
    """Every output path (name -> path or None) can be written, and no two are the same file."""
    from lga.io import check_output_path  # PyArrow: see the module docstring

    seen: dict[str, str] = {}
    for name, path in paths.items():
        if path is None:
            continue
        real = os.path.realpath(check_output_path(path, name))
        if real in seen:
            raise ParameterError(
                f"{name}={path!r}: must differ from {seen[real]}= (one file per output)"
            )
        seen[real] = name


def _recirculates(scene, overrides: dict) -> bool:
    """Whether a scene point runs the avalanche protocol (``recirculate`` true)."""
    names = {p.name for p in scene.params}
    if "recirculate" not in names:
        return False
    spec = scene.param("recirculate")
    return bool(
        spec.convert(overrides["recirculate"]) if "recirculate" in overrides else spec.default
    )


def cmd_run(args) -> int:
    scene = get_scene(args.scene)
    overrides = parse_sets(args.set)
    seeds = parse_seeds(args.seeds)
    # every option is checked, whether or not the output that uses it is asked for
    number = {
        name: check_option(name, getattr(args, name))
        for name in (
            "master_seed",
            "precision_bits",
            "record_every",
            "snapshot_every",
            "quiet_steps",
            "threads",
        )
    }
    steps = check_option("steps", args.steps) if args.steps is not None else scene.steps
    outputs = {name: getattr(args, name) for name in RUN_OUTPUTS}
    check_outputs(outputs)
    if args.avalanches and not _recirculates(scene, overrides):
        raise ParameterError(
            "avalanches: needs --set recirculate=true (a parameter of the hopper and jam scenes)"
        )
    paths = {RUN_OUTPUTS[name]: path for name, path in outputs.items() if path}
    opts = RunOptions.from_outputs(
        paths,
        steps=steps,
        seeds=seeds,
        master_seed=number["master_seed"],
        precision_bits=number["precision_bits"],
        record_every=number["record_every"],
        snapshot_every=number["snapshot_every"],
        quiet_steps=number["quiet_steps"],
        threads=number["threads"],
    )
    if sys.stderr.isatty() and not args.no_progress:
        opts.progress = ProgressBar(opts.steps, len(seeds))
    from lga.sweeps.runner import report_lines, run_point  # the engine: see the module docstring

    # checks parameters and memory, then simulates and writes the files
    res, wall = run_point(args.scene, overrides, opts, paths)
    if not paths:
        print("lga: note: no output file given; printing the summary only", file=sys.stderr)
    if res.params["mu"] > 0 and not res.params["friction"]:
        print(
            f"lga: note: mu={res.params['mu']:g} had no effect: friction is false", file=sys.stderr
        )
    for line in report_lines(res, wall)[:-1]:  # one line per seed
        print(line)
    summary = res.summary()
    H, W = res.params["H"], res.params["W"]
    simulated = int(summary["stop_step"].sum())
    print(
        f"{len(res.seeds)} runs in {wall:.2f} s ({H * W * simulated / max(wall, 1e-9) / 1e6:.0f} M "
        "site updates/s including start-up)",
        file=sys.stderr,
    )
    return 0


def _number(
    name: str, text: str, kind: type, low: float, high: float, allowed: str, open_low: bool = False
):
    """``text`` as ``kind`` in [low, high] (or (low, high] with ``open_low``), else ParameterError."""
    bad = ParameterError(f"{name}={text!r}: must be {kind.__name__} in {allowed}")
    try:
        value = kind(text)
    except (TypeError, ValueError):
        raise bad from None
    if not (low < value if open_low else low <= value) or not value <= high:
        raise bad
    return value


def cmd_animate(args) -> int:
    from lga.io import check_output_path, read_snapshots  # PyArrow: see the module docstring

    fps = _number("fps", args.fps, float, FPS_LOW, FPS_HIGH, FPS_RANGE)
    scale = _number("scale", args.scale, int, 1, 16, SCALE_RANGE)
    check_output_path(args.out, "out")
    if os.path.realpath(args.out) == os.path.realpath(args.snapshots):
        raise ParameterError(f"out={args.out!r}: must differ from the snapshot file")
    data = read_snapshots(args.snapshots)
    seeds = [int(s) for s in data["seeds"]]
    j = 0
    if args.seed is not None:
        try:
            j = seeds.index(int(args.seed))
        except ValueError:
            raise ParameterError(f"seed={args.seed!r}: must be one of {seeds}") from None

    frames = [
        raster(data["cells"][j, t], data["locked"][j, t]) for t in range(data["cells"].shape[1])
    ]
    write_gif(frames, args.out, fps=fps, scale=scale)
    return 0


def run_batch(argv: list[str]) -> int:
    """``lga batch ARGS``: :func:`lga.sweeps.batch.main` (exit status and messages its own)."""
    from lga.sweeps import batch  # the engine: see the module docstring

    return batch.main(argv)


def run_adapt(argv: list[str]) -> int:
    """``lga adapt ARGS``: :func:`lga.sweeps.adapt.driver.main`."""
    from lga.sweeps.adapt import driver  # the engine: see the module docstring

    return driver.main(argv)


#: commands that parse their own arguments
DELEGATED = {"batch": run_batch, "adapt": run_adapt}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] in DELEGATED:
        return DELEGATED[argv[0]](argv[1:])
    io = sys.modules.get("lga.io")
    mark = io.written() if io is not None else 0  # files written before this command
    try:
        args = _parser().parse_args(argv)
        if args.command == "scenes":
            return cmd_scenes(args)
        if args.command == "run":
            return cmd_run(args)
        if args.command == "animate":
            return cmd_animate(args)
    except (ParameterError, UsageError) as err:
        print(f"lga: error: {err}", file=sys.stderr)
        return 2
    except OSError as err:  # a file that went away or could not be written after the checks
        # the outputs of this command written before the failure go too: a run's files are
        # all there or none is (a full disk after the trace must not leave the trace behind)
        removed = sys.modules["lga.io"].remove_written(mark) if "lga.io" in sys.modules else []
        note = f" (removed the outputs written before: {', '.join(map(str, removed))})"
        print(f"lga: error: {err}{note if removed else ''}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # Ctrl-C (SIGINT): outputs already written are removed
        if "lga.io" in sys.modules:
            sys.modules["lga.io"].remove_written(mark)
        print("lga: interrupted", file=sys.stderr)
        return 130
    return 1


if __name__ == "__main__":
    sys.exit(main())
