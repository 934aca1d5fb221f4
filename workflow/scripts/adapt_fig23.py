"""Fig. 23: the critical density against the outlet width, from the adaptive sweep
jam_outlet_adapt: rho_c(D) with its 95 % profile-likelihood interval (left) and the runs each
width needed (right); a width that did not reach its target is drawn hollow."""

import matplotlib.pyplot as plt
import numpy as np
import plotting

from lga.io import read_frame


def draw(crit):
    crit = crit.sort_values("outlet_width")
    fig, (left, right) = plt.subplots(1, 2, figsize=(9.0, 3.4), layout="constrained")
    for met, style in ((True, "o"), (False, "o")):
        part = crit[crit["target_met"] == met]
        if part.empty:
            continue
        err = [part["rho_c"] - part["rho_c_low"], part["rho_c_high"] - part["rho_c"]]
        left.errorbar(
            part["outlet_width"],
            part["rho_c"],
            yerr=np.clip(np.asarray(err, float), 0, None),
            fmt=style,
            capsize=2,
            color="C0",
            mfc="C0" if met else "none",
            label="target met" if met else "target not met",
        )
    left.plot(crit["outlet_width"], crit["rho_c"], color="C0", lw=0.6)
    left.set_xlabel("outlet width D (cells)")
    left.set_ylabel("critical density rho_c")
    left.legend(fontsize=7)
    left.set_title("rho_c(D), 95 % CI")
    right.bar(crit["outlet_width"], crit["rho_c_n_runs"], color="C2")
    right.set_xlabel("outlet width D (cells)")
    right.set_ylabel("runs")
    right.set_title(f"runs per width ({int(crit['rho_c_n_runs'].sum())} in all)")
    return fig


if __name__ == "__main__":
    # `snakemake` is defined by Snakemake's script directive.
    smk = snakemake  # noqa: F821
    plotting.setup(smk)
    plotting.save(draw(read_frame(smk.input.critical)), smk.output.png, smk.output.pdf)
