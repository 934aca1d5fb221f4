"""Tables of an adaptive sweep from the plan that ends its rounds (rule adapt_final).

summary.parquet: every run (sorted by slice, the slice's round, value, seed); critical.parquet:
one row per slice (lga.adapt.critical_rows, plus the peak-flow density of lga.stats);
rounds.parquet: one row per slice and round (runs so far, estimate and interval).
"""

import json
import logging
from pathlib import Path

import pandas as pd
from workflow_io import log_to

from lga.adapt import Design, critical_rows, round_rows
from lga.io import write_table
from lga.stats import peak_flow_density

PEAK_NAMES = {"rho_peak": "rho_peak", "flow_peak": "flow_peak", "flow_low": "flow_peak_low",
              "flow_high": "flow_peak_high"}  # fmt: skip


def final(smk):
    placement = smk.params.placement
    design = Design(**placement["design"], **smk.params.settings)
    plan = json.loads(Path(smk.input.plan).read_text())
    data = pd.read_parquet(smk.input.data)
    data.insert(0, "sweep", smk.params.sweep)
    meta = {"sweep": smk.params.sweep, "adapt": {**design.placement(), **design.settings()},
            "axes": smk.params.axes}  # fmt: skip
    write_table(data, smk.output.summary, meta)

    crit = critical_rows(plan, design, smk.params.confidence)
    for row in crit:
        runs = data[data["slice"] == row["slice"]]
        peak = peak_flow_density(runs.rename(columns={design.axis: "density"}),
                                 n_resamples=smk.params.n_resamples,
                                 confidence=smk.params.confidence, seed=smk.params.seed)  # fmt: skip
        row.update({PEAK_NAMES.get(k, f"rho_peak_{k}"): v for k, v in peak.items()})
    crit = pd.DataFrame(crit)
    crit.insert(0, "sweep", smk.params.sweep)
    write_table(crit, smk.output.critical, meta)
    rounds = pd.DataFrame(round_rows(plan, design))
    rounds.insert(0, "sweep", smk.params.sweep)
    write_table(rounds, smk.output.rounds, meta)
    logging.info("critical:\n%s", crit.to_string())


if __name__ == "__main__":
    # `snakemake` is defined by Snakemake's script directive.
    smk = snakemake  # noqa: F821
    log_to(smk)
    final(smk)
