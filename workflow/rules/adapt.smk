# Adaptive sweeps (sweep key `adapt`, docs/adaptive.md). One job per sweep runs its rounds
# (`lga adapt drive`): fit every slice, stop or place the next runs, run them on the
# job's worker processes, repeat. Each round is written to results/sweeps/{sweep}/rounds/ as it
# completes (plan{r}.json, data{r}.parquet, each run's files), so a killed job rerun continues
# where it stopped; a changed target or max_runs (params) reruns the job, which continues from
# the rounds already run. Measured against one checkpoint per round: docs/adaptive.md. One
# thread (config `threads`) like a simulation job: the fits between rounds are serial, so a
# job holding two cores left one idle for most of its time (docs/performance.md).


# A rerun of the job (a changed target, a killed journal) first removes the figures drawn from
# the sweep's tables (param `stale`: adapt_figure, and Figs. 22-23 when they draw this sweep):
# Snakemake removes the tables of a job that fails (a SIGTERM, a kill) and then takes an
# existing figure whose inputs are missing for up to date ("Nothing to be done"), so a figure
# left beside tables about to change would be kept, drawn from tables that are no more.
rule adapt_sweep:
    output:
        summary="results/sweeps/{sweep}/summary.parquet",
        critical="results/sweeps/{sweep}/critical.parquet",
        rounds="results/sweeps/{sweep}/rounds.parquet",
    log:
        "results/logs/adapt/{sweep}.log",
    wildcard_constraints:
        sweep=adapt_choice(),
    group:
        "adapt"
    conda:
        "../envs/lga.yaml"
    threads: config["threads"]
    resources:
        mem_mb=config["sim_resources"]["mem_mb"],
        runtime=config["sim_resources"]["runtime"],
    params:
        spec=adapt_spec,
        journal=lambda wildcards: adapt_dir(wildcards.sweep),
        confidence=config["confidence"],
        n_resamples=config["bootstrap_resamples"],
        seed=config["master_seed"],
        stale=lambda wildcards: [
            f"results/figures/{fig}.{ext}"
            for fig in [f"adapt_{wildcards.sweep}"]
            + [f for f, name in ADAPT_FIGURES.items() if name == wildcards.sweep]
            for ext in ("png", "pdf")
        ],
    shell:
        "rm -f {params.stale}; lga adapt drive --spec {params.spec} --journal {params.journal}"
        " --summary {output.summary} --critical {output.critical} --rounds {output.rounds}"
        " --workers {threads} --confidence {params.confidence}"
        " --n-resamples {params.n_resamples} --seed {params.seed} > {log} 2>&1"


rule adapt_figure:
    input:
        critical="results/sweeps/{sweep}/critical.parquet",
        rounds="results/sweeps/{sweep}/rounds.parquet",
        summary="results/sweeps/{sweep}/summary.parquet",
        compare=lambda wildcards: adapt_compare(wildcards.sweep),
    output:
        png=report(
            "results/figures/adapt_{sweep}.png",
            caption="../report/adapt.rst",
            category="Adaptive sweeps",
        ),
        pdf="results/figures/adapt_{sweep}.pdf",
    log:
        "results/logs/figures/adapt_{sweep}.log",
    wildcard_constraints:
        sweep=adapt_choice(),
    localrule: True
    conda:
        "../envs/lga.yaml"
    params:
        sweep="{sweep}",
        axis=lambda wildcards: ADAPTIVE[wildcards.sweep].adapt.axis,
        compare=lambda wildcards: ADAPTIVE[wildcards.sweep].adapt.compare,
    script:
        "../scripts/adapt_figure.py"


# Figs. 22-23 (science from adaptive sweeps, ADAPT_FIGURES): rho_c(g, p) and rho_c(D).
rule fig22:
    input:
        critical=f"results/sweeps/{ADAPT_FIGURES['fig22']}/critical.parquet",
    output:
        png=report(
            "results/figures/fig22.png",
            caption="../report/fig22.rst",
            category="Jamming",
        ),
        pdf="results/figures/fig22.pdf",
    log:
        "results/logs/figures/fig22.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    script:
        "../scripts/adapt_fig22.py"


rule fig23:
    input:
        critical=f"results/sweeps/{ADAPT_FIGURES['fig23']}/critical.parquet",
    output:
        png=report(
            "results/figures/fig23.png",
            caption="../report/fig23.rst",
            category="Jamming",
        ),
        pdf="results/figures/fig23.pdf",
    log:
        "results/logs/figures/fig23.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    script:
        "../scripts/adapt_fig23.py"
