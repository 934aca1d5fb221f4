"""Critical outlet width D_c (logistic fit of jam vs outlet width) of a sweep.

One row per combination of the sweep's axes other than `outlet_width` (per density, for the
clogging sweep). Columns from `lga.analysis.clogging.critical_width`, prefixed `d_c_` except `d_c`
itself: d_c, d_c_low, d_c_high, d_c_width, d_c_status, d_c_method, d_c_n_runs, d_c_n_widths,
d_c_separated_fraction, d_c_upper, d_c_gof_deviance, d_c_gof_p (the logistic's goodness of
fit, lga.analysis.transition.logistic_gof); then confidence and n_resamples. The physical cap of the
width (`d_upper`, which closes brackets the data leave open) is the container's inner width
W - 2.
"""

import logging

from workflow_io import fit_job, log_to, write_table

from lga.analysis.clogging import critical_width_table
from lga.io import read_frame


def main(path, sweep, by, confidence, n_resamples, seed, out):
    summary = read_frame(path)
    table = critical_width_table(summary, by, confidence, n_resamples, seed)
    for row in table.to_dict("records"):
        logging.info("%s", row)
    table.insert(0, "sweep", sweep)
    meta = {"sweep": sweep, "by": by, "confidence": confidence, "n_resamples": n_resamples}
    write_table(table, out, meta)


if __name__ == "__main__":
    # `snakemake` is defined by Snakemake's script directive.
    smk = snakemake  # noqa: F821
    log_to(smk)
    main(**fit_job(smk))
