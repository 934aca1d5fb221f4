# Clogging against the outlet width (Figs. 14 and 15): the critical width D_c per density, the
# step of the first clog of every run, its survival function and exponential fit per point.
# The source sweep is config `figures/fig14` (jam probability) and `figures/fig15` (time to
# clog); both need an `outlet_width` axis, fig14 also a density axis, fig15 a trace at every step.


# Checked when the workflow starts: the axes and outputs each figure's sweep needs.
for fig, need in (("fig14", ["outlet_width", "density"]), ("fig15", ["outlet_width"])):
    if fig not in FIGURES:
        continue
    clog_source = SWEEPS[FIGURES[fig][0]]
    missing = [axis for axis in need if axis not in clog_source.axes]
    if missing:
        raise WorkflowError(
            f"config key 'figures/{fig}': sweep '{clog_source.name}' ({clog_source.file}) "
            f"has no axis {', '.join(missing)}"
        )
    if fig == "fig15" and clog_source.record_every != 1:
        raise WorkflowError(
            f"config key 'figures/{fig}': sweep '{clog_source.name}' ({clog_source.file}) "
            "must record its trace at every step (record_every: 1) to date the first clog"
        )


rule clog_width:
    input:
        "results/sweeps/{sweep}/summary.parquet",
    output:
        "results/sweeps/{sweep}/critical_width.parquet",
    log:
        "results/logs/clog_width/{sweep}.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    params:
        sweep="{sweep}",
        # one D_c row per combination of the axes other than the outlet width
        by=lambda wildcards: [
            k for k in SWEEPS[wildcards.sweep].axes if k != "outlet_width"
        ],
        confidence=config["confidence"],
        n_resamples=config["bootstrap_resamples"],
        seed=config["master_seed"],
    script:
        "../scripts/clog_width.py"


rule clog_times:
    input:
        traces=lambda wildcards: sweep_files(wildcards.sweep, "trace"),
        summary="results/sweeps/{sweep}/summary.parquet",
    output:
        runs="results/sweeps/{sweep}/first_clog.parquet",
        fits="results/sweeps/{sweep}/clog_time.parquet",
        survival="results/sweeps/{sweep}/survival.parquet",
    log:
        "results/logs/clog_times/{sweep}.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    params:
        sweep="{sweep}",
        points=lambda wildcards: SWEEPS[wildcards.sweep].points,
        steps=lambda wildcards: SWEEPS[wildcards.sweep].steps,
        quiet_steps=lambda wildcards: SWEEPS[wildcards.sweep].quiet_steps,
        confidence=config["confidence"],
        expect=lambda wildcards: sweep_expectation(
            SWEEPS[wildcards.sweep], config["master_seed"]
        ),
    script:
        "../scripts/clog_times.py"


rule fig14:
    input:
        stats=lambda wildcards: figure_table("fig14", "stats"),
        critical=lambda wildcards: figure_table("fig14", "critical"),
        width=lambda wildcards: figure_table("fig14", "critical_width"),
    output:
        png=report(
            "results/figures/fig14.png",
            caption="../report/fig14.rst",
            category="Clogging",
        ),
        pdf="results/figures/fig14.pdf",
    log:
        "results/logs/figures/fig14.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    params:
        confidence=config["confidence"],
    script:
        "../scripts/clog_fig14.py"


rule fig15:
    input:
        fits=lambda wildcards: figure_table("fig15", "clog_time"),
        survival=lambda wildcards: figure_table("fig15", "survival"),
    output:
        png=report(
            "results/figures/fig15.png",
            caption="../report/fig15.rst",
            category="Clogging",
        ),
        pdf="results/figures/fig15.pdf",
    log:
        "results/logs/figures/fig15.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    params:
        confidence=config["confidence"],
    script:
        "../scripts/clog_fig15.py"


# Avalanches between clogs (Fig. 19): the source sweep (config `figures/fig19`) runs the jam
# scene with `recirculate: true` and an `outlet_width` axis, with `avalanches` output.
rule clog_avalanches:
    input:
        lambda wildcards: sweep_files(wildcards.sweep, "avalanches"),
    output:
        runs="results/sweeps/{sweep}/avalanche_runs.parquet",
        stats="results/sweeps/{sweep}/avalanche_stats.parquet",
        collapse="results/sweeps/{sweep}/avalanche_collapse.parquet",
        laws="results/sweeps/{sweep}/avalanche_laws.parquet",
    log:
        "results/logs/clog_avalanches/{sweep}.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    params:
        sweep="{sweep}",
        points=lambda wildcards: list(SWEEPS[wildcards.sweep].points),
        confidence=config["confidence"],
        n_resamples=config["bootstrap_resamples"],
        seed=config["master_seed"],
        expect=lambda wildcards: sweep_expectation(
            SWEEPS[wildcards.sweep], config["master_seed"]
        ),
    script:
        "../scripts/clog_avalanches.py"


rule fig19:
    input:
        runs=lambda wildcards: figure_table("fig19", "avalanche_runs"),
        stats=lambda wildcards: figure_table("fig19", "avalanche_stats"),
        collapse=lambda wildcards: figure_table("fig19", "avalanche_collapse"),
        laws=lambda wildcards: figure_table("fig19", "avalanche_laws"),
    output:
        png=report(
            "results/figures/fig19.png",
            caption="../report/fig19.rst",
            category="Clogging",
        ),
        pdf="results/figures/fig19.pdf",
    log:
        "results/logs/figures/fig19.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    script:
        "../scripts/clog_fig19.py"


# Avalanches and clog times with the protocol's additions removed (Fig. 21):
# any sweep with `avalanches` output (the funnel of fig19, the flat silo AVALANCHE_FLAT).
rule clog_steady:
    input:
        avalanches=lambda wildcards: sweep_files(wildcards.sweep, "avalanches"),
        summary="results/sweeps/{sweep}/summary.parquet",
    output:
        records="results/sweeps/{sweep}/avalanche_records.parquet",
        sizes="results/sweeps/{sweep}/avalanche_sizes.parquet",
        laws="results/sweeps/{sweep}/avalanche_size_laws.parquet",
    log:
        "results/logs/clog_steady/{sweep}.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    params:
        sweep="{sweep}",
        points=lambda wildcards: list(SWEEPS[wildcards.sweep].points),
        steps=lambda wildcards: SWEEPS[wildcards.sweep].steps,
        confidence=config["confidence"],
        n_resamples=config["bootstrap_resamples"],
        seed=config["master_seed"],
        expect=lambda wildcards: sweep_expectation(
            SWEEPS[wildcards.sweep], config["master_seed"]
        ),
    script:
        "../scripts/clog_steady.py"


rule fig21:
    input:
        funnel=lambda wildcards: figure_table("fig19", "avalanche_sizes"),
        funnel_laws=lambda wildcards: figure_table("fig19", "avalanche_size_laws"),
        flat=f"results/sweeps/{AVALANCHE_FLAT}/avalanche_sizes.parquet",
        flat_laws=f"results/sweeps/{AVALANCHE_FLAT}/avalanche_size_laws.parquet",
        fresh=lambda wildcards: figure_table("fig15", "clog_time"),
    output:
        png=report(
            "results/figures/fig21.png",
            caption="../report/fig21.rst",
            category="Clogging",
        ),
        pdf="results/figures/fig21.pdf",
    log:
        "results/logs/figures/fig21.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    params:
        confidence=config["confidence"],
        density=lambda wildcards: SWEEPS[FIGURES["fig19"][0]].params(
            next(iter(SWEEPS[FIGURES["fig19"][0]].points))
        )["density"],
    script:
        "../scripts/clog_fig21.py"
