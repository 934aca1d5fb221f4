"""Running an adaptive sweep's rounds (``lga adapt drive``): each round's tasks on worker
processes, a journal of the rounds for recovery and continuation, and the sweep's tables.

pandas and :mod:`lga.analysis.stats` (SciPy) are imported where they are used: the worker
processes import this module for :func:`run_job`, which needs neither.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import multiprocessing
import shutil
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from lga.io import CorruptFileError, atomic_path, read_frame, read_many, read_meta, write_table
from lga.options import RunOptions
from lga.sweeps.adapt.plan import critical_rows, finished, make_plan, round_rows
from lga.sweeps.design import INTERVAL, Design
from lga.sweeps.points import OUTPUT_FILES, meta_mismatch
from lga.sweeps.runner import output_paths, report_lines, run_point


def run_job(plan: dict, job: int, root: str, spec: dict) -> str:
    """Run the points of task ``job`` of a round's plan; each point's files go to
    ``ROOT/POINT/`` as ``lga batch`` writes them (:func:`lga.sweeps.runner.run_point`). A point
    whose files all exist and stand for it (:func:`stale_file`: scene, parameters, the plan's
    seeds, steps, master seed; files are renamed into place only when complete) is skipped;
    a file damaged or made for another point is named in the log and the point runs again.
    Returns the log lines."""
    outputs = spec["outputs"]
    lines = []
    for run in plan["jobs"][job]:
        values = {**plan["slices"][run["slice"]]["values"], plan["axis"]: run["value"]}
        paths = output_paths(Path(root) / run["point"], outputs)
        if all(path.exists() for path in paths.values()):
            expected = {
                "scene": spec["scene"],
                "params": {**spec["fixed"], **values},
                "seeds": run["seeds"],
                "steps": spec["steps"],
                "master_seed": spec["master_seed"],
            }
            stale = stale_file(paths.values(), expected)
            if stale is None:
                lines.append(f"{run['point']} (slice {run['slice']}): complete, skipped")
                continue
            lines.append(f"{stale}; run again")
        # outputs are summary and at most trace (lga.sweeps.design.check_block)
        opts = RunOptions.from_outputs(
            outputs,
            steps=spec["steps"],
            seeds=list(run["seeds"]),
            master_seed=spec["master_seed"],
            precision_bits=spec["precision_bits"],
            record_every=spec["record_every"],
            quiet_steps=spec["quiet_steps"],
            threads=1,
        )
        res, wall = run_point(spec["scene"], {**spec["fixed"], **values}, opts, paths)
        lines.append(f"{run['point']} (slice {run['slice']})")
        lines += report_lines(res, wall)
    return "\n".join(lines)


def stale_file(paths, expected: Mapping[str, Any]) -> str | None:
    """Why one of a run's existing files cannot be kept (one line naming it: damaged, or its
    metadata stand for another point or other seeds, :func:`lga.sweeps.points.meta_mismatch`),
    or ``None`` when every file is the run's own."""
    for path in paths:
        try:
            meta = read_meta(path)
        except (CorruptFileError, OSError) as err:
            return f"{path}: {' '.join(str(err).split())}"
        found = meta_mismatch(meta, **expected)
        if found is not None:
            name, there, here = found
            return f"{path}: {name} is {there} in the file, {here} for this run"
    return None


def _run_task(args):
    return run_job(*args)


def journal_key(spec: Mapping[str, Any]) -> str:
    """Digest of everything the rounds depend on besides the data and the stopping settings:
    a journal made under another key is started anew."""
    skip = ("settings", "name", "slice_order")
    keep = {key: value for key, value in spec.items() if key not in skip}
    keep["interval"] = INTERVAL
    text = json.dumps(keep, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _write_json(path: Path, value) -> None:
    with atomic_path(path) as tmp:
        Path(tmp).write_text(json.dumps(value, indent=1, sort_keys=True) + "\n")


def round_runs(plan: Mapping[str, Any], journal: Path):
    """Every run of one round (summary rows) with its slice, the slice's round and its point."""
    import pandas as pd

    paths, tags = [], []
    for j, job in enumerate(plan["jobs"]):
        for run in job:
            folder = journal / f"r{plan['round']}" / f"job{j}" / run["point"]
            paths.append(folder / OUTPUT_FILES["summary"])
            tags.append((run["slice"], plan["slices"][run["slice"]]["round"], run["point"]))
    if not paths:
        return pd.DataFrame()
    frame, _, rows = read_many(paths)
    for i, column in enumerate(("slice", "round", "point")):
        values = np.array([tag[i] for tag in tags], dtype=object)
        frame.insert(i, column, np.repeat(values, rows))
    frame["round"] = frame["round"].astype(np.int64)
    return frame


def plan_digest(plan: Mapping[str, Any]) -> str:
    """SHA-256 of a plan without its own ``digest`` (canonical JSON): written into each plan
    and checked when the journal is read, so a plan changed after it was written is seen."""
    body = {k: v for k, v in plan.items() if k != "digest"}
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()


def _read_plan(path: Path, key: str) -> tuple[dict | None, str]:
    """A journal's plan, or ``None`` and why it cannot be used: unreadable, torn (not JSON),
    its digest does not match (changed after it was written), or made under another key."""
    try:
        plan = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as err:
        return None, f"{path.name} cannot be read ({' '.join(str(err).split())})"
    if not isinstance(plan, dict) or plan.get("digest") != plan_digest(plan):
        return None, f"{path.name} does not match its digest (torn or changed by hand)"
    if plan.get("key") != key:
        return None, ""  # another design, seed or model: the journal starts anew
    return plan, ""


def load_journal(journal: Path, key: str, log=print):
    """The rounds already run: ``(plans, data)`` of the last complete round, or ``([], None)``.

    A plan is written after its data, so a plan marks a complete round; the journal ends before
    the first plan that is torn, fails its digest (:func:`plan_digest`) or whose data
    (``data{r}.parquet``) is missing or damaged, with a one-line note in ``log``, and the
    files of the rounds after it are removed: the round before reruns (its run files are
    kept where they stand for their runs, :func:`run_job`)."""

    plans: list[dict] = []
    datas: list = []
    r = 0
    while (journal / f"plan{r}.json").exists():
        plan, why = _read_plan(journal / f"plan{r}.json", key)
        if plan is None:
            if why:
                log(f"journal {journal}: {why}; the journal ends before round {r}")
            break
        try:
            data = read_frame(journal / f"data{r}.parquet")  # page checksums verified
        except (CorruptFileError, OSError) as err:
            log(
                f"journal {journal}: data{r}.parquet is missing or damaged "
                f"({' '.join(str(err).split())}); the journal ends before round {r}"
            )
            break
        plans.append(plan)
        datas.append(data)
        r += 1
    if plans:
        _remove_after(journal, len(plans))
    if not plans:
        return [], None
    return plans, datas[-1]


def _remove_after(journal: Path, n: int) -> None:
    """Remove the plans and data of rounds ``n`` and later, and the run files of rounds after
    ``n - 1`` (round ``n - 1`` reruns from its plan, keeping its files that stand for it)."""
    for path in journal.glob("*"):
        name = path.name
        for prefix, suffix, first in (("plan", ".json", n), ("data", ".parquet", n), ("r", "", n)):
            number = name[len(prefix) : len(name) - len(suffix) or None]
            if name.startswith(prefix) and name.endswith(suffix) and number.isdigit():
                if int(number) >= first:
                    if path.is_dir():
                        shutil.rmtree(path)
                    else:
                        path.unlink()


def drive(
    spec: dict,
    journal: str,
    out: Mapping[str, str],
    *,
    workers: int = 1,
    confidence: float = 0.95,
    n_resamples: int = 2000,
    seed: int = 0,
    log=print,
) -> dict:
    """Run an adaptive sweep's rounds until every slice has stopped; write its tables.

    ``spec``: the sweep (keys ``name``, ``scene``, ``fixed``, ``slices``, ``design`` (a
    :class:`Design` as a dict), ``steps``, ``cells``, ``master_seed``, ``precision_bits``,
    ``record_every``, ``quiet_steps``, ``outputs``, ``axes``, ``settings``, optionally
    ``slice_order``: the order of the rows of the tables). ``journal``: the
    folder of the rounds: ``plan{r}.json`` (fits, states and runs of round r),
    ``data{r}.parquet`` (every run before round r) and ``r{r}/job{j}/POINT/`` (each run's files).
    The rounds found there under the same key (:func:`journal_key`) are kept, so a run killed
    at any moment continues where it stopped, with the same result, and a changed target or
    max_runs continues from the rounds already run. ``out``: paths of the tables ``summary``,
    ``critical``, ``rounds``. ``workers``: worker processes that run a round's tasks (1: this
    process runs them). Returns the last plan.
    """
    import pandas as pd

    design = Design(**{**spec["design"], **spec["settings"]})
    key = journal_key(spec)
    folder = Path(journal)
    plans, data = load_journal(folder, key, log)
    if not plans and folder.exists():
        shutil.rmtree(folder)  # rounds of another design, seed or model: start anew
    common = dict(
        sweep=spec["name"],
        scene=spec["scene"],
        fixed=spec["fixed"],
        slices=spec["slices"],
        design=design,
        master_seed=spec["master_seed"],
        steps=spec["steps"],
        cells=spec["cells"],
        confidence=confidence,
    )
    if not plans:
        plan = {**make_plan(**common, round_index=0, data=None, previous=None), "key": key}
        plan["digest"] = plan_digest(plan)
        data = pd.DataFrame({"slice": pd.Series([], dtype=object)})
        write_table(data, folder / "data0.parquet", {"sweep": spec["name"], "round": 0})
        _write_json(folder / "plan0.json", plan)
        plans = [plan]
    else:
        log(f"resuming after round {len(plans) - 1} ({len(data)} runs)")
    pool = None
    try:
        while not finished(plans[-1], design):
            plan = plans[-1]
            r = plan["round"]
            t0 = time.perf_counter()
            tasks = [
                (plan, j, str(folder / f"r{r}" / f"job{j}"), spec) for j in range(len(plan["jobs"]))
            ]
            if workers > 1 and len(tasks) > 1 and pool is None:
                pool = multiprocessing.get_context("spawn").Pool(workers)
            texts = pool.map(_run_task, tasks) if pool and len(tasks) > 1 else map(_run_task, tasks)
            for text in texts:
                if text:
                    log(text)
            new = round_runs(plan, folder)
            data = pd.concat([f for f in (data, new) if len(f)], ignore_index=True)
            data = data.sort_values(["slice", "round", design.axis, "seed"], kind="stable")
            data = data.reset_index(drop=True)
            nxt = {**make_plan(**common, round_index=r + 1, data=data, previous=plan),
                   "key": key}  # fmt: skip
            nxt["digest"] = plan_digest(nxt)
            write_table(
                data, folder / f"data{r + 1}.parquet", {"sweep": spec["name"], "round": r + 1}
            )
            _write_json(folder / f"plan{r + 1}.json", nxt)
            plans.append(nxt)
            states = {name: sl["state"] for name, sl in nxt["slices"].items()}
            log(
                f"round {r}: {plan['runs']} runs in {time.perf_counter() - t0:.2f} s; "
                f"next {nxt['runs']} runs; slices {states}"
            )
    finally:
        if pool is not None:
            pool.close()
            pool.join()
    write_tables(
        plans[-1],
        data,
        design,
        spec,
        out,
        confidence=confidence,
        n_resamples=n_resamples,
        seed=seed,
    )
    return plans[-1]


PEAK_NAMES = {"rho_peak": "rho_peak", "flow_peak": "flow_peak", "flow_low": "flow_peak_low",
              "flow_high": "flow_peak_high"}  # fmt: skip


def write_tables(plan, data, design: Design, spec, out, *, confidence, n_resamples, seed):
    """The sweep's tables: ``summary`` (every run, sorted by slice, the slice's round, value,
    seed), ``critical`` (one row per slice, :func:`critical_rows` and the peak-flow density of
    :func:`lga.analysis.stats.peak_flow_density`), ``rounds`` (one row per slice and round)."""
    import pandas as pd

    from lga.analysis.stats import peak_flow_density  # SciPy: see the module docstring

    name = spec["name"]
    meta = {"sweep": name, "adapt": {**design.placement(), **design.settings()},
            "axes": spec["axes"]}  # fmt: skip
    summary = data.copy()
    summary.insert(0, "sweep", name)
    write_table(summary, out["summary"], meta)
    crit = critical_rows(plan, design, confidence)
    for row in crit:
        runs = data[data["slice"] == row["slice"]].rename(columns={design.axis: "density"})
        peak = peak_flow_density(runs, n_resamples=n_resamples, confidence=confidence, seed=seed)
        row.update({PEAK_NAMES.get(k, f"rho_peak_{k}"): v for k, v in peak.items()})
    # the slices' axis values with the types of the run table (the plans hold canonical text)
    first = data.drop_duplicates("slice").set_index("slice")
    crit = pd.DataFrame(crit)
    rounds = pd.DataFrame(round_rows(plan, design))
    # the sweep's slice order (the product of its axes; a JSON spec may have sorted the keys)
    order = {name: i for i, name in enumerate(spec.get("slice_order", spec["slices"]))}
    for table, key in ((crit, "critical"), (rounds, "rounds")):
        table = table.sort_values("slice", key=lambda col: col.map(order), kind="stable")
        table = table.reset_index(drop=True)
        for axis in spec["axes"]:
            table[axis] = table["slice"].map(first[axis])
        table.insert(0, "sweep", name)
        write_table(table, out[key], meta)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="lga adapt", description="Adaptive sweeps.")
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("drive", help="run an adaptive sweep's rounds and write its tables")
    run.add_argument(
        "--spec", required=True, help="JSON of the sweep (see lga.sweeps.adapt.driver.drive)"
    )
    run.add_argument("--journal", required=True, help="folder of the rounds")
    for table in ("summary", "critical", "rounds"):
        run.add_argument(f"--{table}", required=True, help=f"path of the {table} table")
    run.add_argument(
        "--workers",
        type=int,
        default=1,
        help="worker processes that run a round's points (1: this process)",
    )
    run.add_argument("--confidence", type=float, default=0.95)
    run.add_argument("--n-resamples", type=int, default=2000)
    run.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    out = {"summary": args.summary, "critical": args.critical, "rounds": args.rounds}
    plan = drive(
        json.loads(args.spec),
        args.journal,
        out,
        workers=args.workers,
        confidence=args.confidence,
        n_resamples=args.n_resamples,
        seed=args.seed,
        log=lambda text: print(text, flush=True),
    )
    states = {name: sl["state"] for name, sl in plan["slices"].items()}
    print(f"{plan['round']} rounds in {time.perf_counter() - t0:.2f} s; slices {states}")
    return 0
