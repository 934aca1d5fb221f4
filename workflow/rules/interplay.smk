# Jamming and density waves in one container (issue 24, parts 1-2): the tall recirculating
# silo of config/sweeps/interplay.yaml is simulated again here, one job per point, and each
# run is measured in memory (its row densities at every step are too large to keep).

# Tables, sweep name and measurement settings: workflow/rules/common.smk (interplay section).


rule interplay_point:
    output:
        runs="results/sweeps/{sweep}/{point}/interplay_runs.parquet",
        events="results/sweeps/{sweep}/{point}/interplay_events.parquet",
        profiles="results/sweeps/{sweep}/{point}/interplay_profiles.parquet",
    log:
        "results/logs/interplay/{sweep}/{point}.log",
    wildcard_constraints:
        sweep=sweep_choice(INTERPLAY_SWEEPS.values()),
    conda:
        "../envs/lga.yaml"
    resources:
        mem_mb=2000,
        runtime=30,
    params:
        scene=lambda wildcards: SWEEPS[wildcards.sweep].scene,
        values=lambda wildcards: SWEEPS[wildcards.sweep].params(wildcards.point),
        point_values=lambda wildcards: SWEEPS[wildcards.sweep].points[wildcards.point],
        point="{point}",
        steps=lambda wildcards: SWEEPS[wildcards.sweep].steps,
        seeds=lambda wildcards: SWEEPS[wildcards.sweep].seeds,
        master_seed=config["master_seed"],
        measure=INTERPLAY_MEASURE,
    script:
        "../scripts/interplay_point.py"


rule interplay_table:
    input:
        runs=lambda wildcards: interplay_inputs(wildcards.sweep, "interplay_runs"),
        events=lambda wildcards: interplay_inputs(wildcards.sweep, "interplay_events"),
        profiles=lambda wildcards: interplay_inputs(
            wildcards.sweep, "interplay_profiles"
        ),
    output:
        runs="results/sweeps/{sweep}/interplay_runs.parquet",
        stats="results/sweeps/{sweep}/interplay.parquet",
        profiles="results/sweeps/{sweep}/interplay_profiles.parquet",
    log:
        "results/logs/interplay/{sweep}.log",
    wildcard_constraints:
        sweep=sweep_choice(INTERPLAY_SWEEPS.values()),
    conda:
        "../envs/lga.yaml"
    params:
        points=lambda wildcards: list(SWEEPS[wildcards.sweep].points),
        axes=lambda wildcards: list(SWEEPS[wildcards.sweep].axes),
        steps=lambda wildcards: SWEEPS[wildcards.sweep].steps,
        measure=INTERPLAY_MEASURE,
        confidence=config["confidence"],
        n_resamples=config["bootstrap_resamples"],
        seed=config["master_seed"],
    script:
        "../scripts/interplay_table.py"


rule fig24:
    input:
        **interplay_tables(INTERPLAY_SWEEPS["density"]),
        params=interplay_tables(INTERPLAY_SWEEPS["params"])["stats"],
    output:
        png=report(
            "results/figures/fig24.png",
            caption="../report/fig24.rst",
            category="Beyond the paper",
        ),
        pdf="results/figures/fig24.pdf",
    log:
        "results/logs/figures/fig24.log",
    conda:
        "../envs/lga.yaml"
    params:
        measure=INTERPLAY_MEASURE,
        wave_speed=PIPE_WAVE_SPEED,
        confidence=config["confidence"],
    script:
        "../scripts/interplay_fig24.py"


# rho_c of the interplay silo against landing and g: a run is jammed if it clogs at least once.
rule interplay_rhoc:
    input:
        avalanches=lambda wildcards: sweep_files(INTERPLAY_RHOC, "avalanches"),
    output:
        f"results/sweeps/{INTERPLAY_RHOC}/interplay_rhoc.parquet",
    log:
        f"results/logs/interplay/{INTERPLAY_RHOC}_rhoc.log",
    conda:
        "../envs/lga.yaml"
    params:
        points=lambda wildcards: SWEEPS[INTERPLAY_RHOC].points,
        seeds=lambda wildcards: SWEEPS[INTERPLAY_RHOC].seeds,
        confidence=config["confidence"],
        n_resamples=config["bootstrap_resamples"],
        seed=config["master_seed"],
    script:
        "../scripts/interplay_rhoc.py"
