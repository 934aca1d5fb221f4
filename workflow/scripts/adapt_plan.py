"""One round's plan of an adaptive sweep (checkpoint adapt_plan, lga.adapt.make_plan).

Inputs (rounds after the first): the previous plan, every run before the previous round
(`data`) and the previous round's job folders. Outputs: the plan (JSON) and every run so far.
The stopping settings (target half-width, max_runs) are read from the sweep file as it is now,
not from the rule's parameters: a changed target continues from the rounds already run instead
of remaking them (lga.adapt.finished asks for one more round when they changed).
"""

import json
import logging
from pathlib import Path

import numpy as np
import pandas as pd
from workflow_io import log_to

from lga.adapt import Design, make_plan
from lga.io import atomic_path, read_many, write_table
from lga.sweep import OUTPUT_FILES, merge, read_yaml


def current_settings(config, file, sweep):
    """Target half-width and max_runs as the sweep file (with config `sweep_overrides`) reads
    now; the workflow checked both when it started."""
    raw = merge(read_yaml(file), config["sweep_overrides"].get(sweep) or {})
    return {key: raw["adapt"][key] for key in ("halfwidth", "max_runs")}


def round_runs(previous, dirs):
    """Every run of the previous round, with its slice, the slice's round and its point."""
    paths, tags = [], []
    for folder, job in zip(dirs, previous["jobs"], strict=True):
        for run in job:
            paths.append(Path(folder) / run["point"] / OUTPUT_FILES["summary"])
            tags.append((run["slice"], previous["slices"][run["slice"]]["round"], run["point"]))
    if not paths:  # a round that ran nothing (the settings changed after the last round)
        return pd.DataFrame()
    frame, _, rows = read_many(paths)
    for i, column in enumerate(("slice", "round", "point")):
        values = np.array([tag[i] for tag in tags], dtype=object)
        frame.insert(i, column, np.repeat(values, rows))
    frame["round"] = frame["round"].astype(np.int64)
    return frame


def plan_round(smk):
    placement = smk.params.placement
    settings = current_settings(smk.config, smk.params.file, smk.params.sweep)
    design = Design(**placement["design"], halfwidth=float(settings["halfwidth"]),
                    max_runs=int(settings["max_runs"]))  # fmt: skip
    r = int(smk.wildcards.r)
    previous = data = None
    if r > 0:
        previous = json.loads(Path(smk.input.plan).read_text())
        old = pd.read_parquet(smk.input.data)
        new = round_runs(previous, list(smk.input.runs))
        data = pd.concat([frame for frame in (old, new) if len(frame)], ignore_index=True)
        data = data.sort_values(["slice", "round", design.axis, "seed"], kind="stable")
        data = data.reset_index(drop=True)
    plan = make_plan(
        sweep=smk.params.sweep,
        scene=placement["scene"],
        fixed=placement["fixed"],
        slices=placement["slices"],
        design=design,
        master_seed=placement["master_seed"],
        round_index=r,
        steps=placement["steps"],
        cells=placement["cells"],
        data=data,
        previous=previous,
        confidence=smk.params.confidence,
    )
    if data is None:
        data = pd.DataFrame({"slice": pd.Series([], dtype=object)})
    write_table(data, smk.output.data, {"sweep": smk.params.sweep, "round": r})
    with atomic_path(smk.output.plan) as tmp:
        Path(tmp).write_text(json.dumps(plan, indent=1, sort_keys=True) + "\n")
    states = {name: sl["state"] for name, sl in plan["slices"].items()}
    logging.info("round %d: %d runs in %d jobs; slices %s", r, plan["runs"],
                 len(plan["jobs"]), states)  # fmt: skip


if __name__ == "__main__":
    # `snakemake` is defined by Snakemake's script directive.
    smk = snakemake  # noqa: F821
    log_to(smk)
    plan_round(smk)
