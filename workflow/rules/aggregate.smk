# Per-sweep tables: all summaries, per-point statistics, critical density and peak flow, and
# the density-wave numbers of sweeps with space-time output. The summaries of a sweep run with
# chunk manifests are found through its manifests (the aggregate job's inputs).
# Every script that reads per-point files gets the param `expect`: what each point stands for
# (lga.sweeps.points.sweep_expectation), against which it checks each file's metadata.

from lga.sweeps.points import sweep_expectation


rule aggregate:
    input:
        summary_inputs,
    output:
        summary="results/sweeps/{sweep}/summary.parquet",
        stats="results/sweeps/{sweep}/stats.parquet",
    log:
        "results/logs/aggregate/{sweep}.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    params:
        sweep="{sweep}",
        points=lambda wildcards: list(SWEEPS[wildcards.sweep].points),
        root="results/sweeps/{sweep}",
        by=stats_by,
        confidence=config["confidence"],
        n_resamples=config["bootstrap_resamples"],
        seed=config["master_seed"],
        expect=lambda wildcards: sweep_expectation(
            SWEEPS[wildcards.sweep], config["master_seed"]
        ),
    script:
        "../scripts/aggregate.py"


rule critical:
    input:
        "results/sweeps/{sweep}/summary.parquet",
    output:
        "results/sweeps/{sweep}/critical.parquet",
    log:
        "results/logs/critical/{sweep}.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    params:
        sweep="{sweep}",
        by=critical_by,
        confidence=config["confidence"],
        n_resamples=config["bootstrap_resamples"],
        seed=config["master_seed"],
    script:
        "../scripts/critical.py"


rule waves:
    input:
        lambda wildcards: sweep_files(wildcards.sweep, "spacetime"),
    output:
        "results/sweeps/{sweep}/waves.parquet",
    log:
        "results/logs/waves/{sweep}.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    params:
        sweep="{sweep}",
        points=lambda wildcards: list(SWEEPS[wildcards.sweep].points),
        expect=lambda wildcards: sweep_expectation(
            SWEEPS[wildcards.sweep], config["master_seed"]
        ),
    script:
        "../scripts/waves.py"
