"""Critical density (logistic fit of jam vs density) and peak-flow density of a sweep.

One row per combination of the sweep's non-density axes (one row if density is the only axis).
Columns from `lga.analysis.transition.critical_density` are prefixed `rho_c_` (rho_c, rho_c_low, ...), those
from `lga.analysis.stats.peak_flow_density` `rho_peak_` (rho_peak, rho_peak_low, ...) except the peak
flow itself: flow_peak, flow_peak_low, flow_peak_high.
"""

import logging

import pandas as pd
from workflow_io import fit_job, log_to

from lga.analysis.stats import peak_flow_density
from lga.analysis.transition import critical_density
from lga.io import read_frame, write_table

CRITICAL_NAMES = {"rho_c": "rho_c"}
PEAK_NAMES = {
    "rho_peak": "rho_peak",
    "flow_peak": "flow_peak",
    "flow_low": "flow_peak_low",
    "flow_high": "flow_peak_high",
}


def renamed(result, prefix, names):
    """Result keys as table columns: `names` maps some keys, the rest get `prefix`."""
    return {names.get(key, f"{prefix}_{key}"): value for key, value in result.items()}


def critical(path, sweep, by, confidence, n_resamples, seed, out):
    summary = read_frame(path)
    groups = summary.groupby(by, sort=True) if by else [((), summary)]
    rows = []
    for key, group in groups:
        options = {"n_resamples": n_resamples, "confidence": confidence, "seed": seed}
        key = key if isinstance(key, tuple) else (key,)
        row = {"sweep": sweep, **dict(zip(by, key, strict=True))}
        row.update(renamed(critical_density(group, **options), "rho_c", CRITICAL_NAMES))
        row.update(renamed(peak_flow_density(group, **options), "rho_peak", PEAK_NAMES))
        row.update(confidence=confidence, n_resamples=n_resamples)
        rows.append(row)
        logging.info("%s", row)
    meta = {"sweep": sweep, "by": by, "confidence": confidence, "n_resamples": n_resamples}
    write_table(pd.DataFrame(rows), out, meta)


if __name__ == "__main__":
    # `snakemake` is defined by Snakemake's script directive.
    smk = snakemake  # noqa: F821
    log_to(smk)
    critical(**fit_job(smk))
