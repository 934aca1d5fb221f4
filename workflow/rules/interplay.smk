# Jamming and density waves in one container (Fig. 24). The tall recirculating silo of the
# sweeps interplay, interplay_params and interplay_p is simulated here only, one job per point,
# and each run is measured in memory (lga.studies.interplay: its row densities at every step
# are too large to keep); these sweeps are not in SWEEPS, so simulate.smk does not run them.
# The rho_c sweeps (interplay_rhoc, interplay_rhoc_p) are simulated by simulate.smk for their
# clog records. The tables of the three sweeps are made by one job.

# Tables and sweep names: workflow/rules/common.smk (interplay section); the measurement
# settings: config `studies/interplay`.


rule interplay_point:
    output:
        runs="results/sweeps/{sweep}/{point}/interplay_runs.parquet",
        events="results/sweeps/{sweep}/{point}/interplay_events.parquet",
        profiles="results/sweeps/{sweep}/{point}/interplay_profiles.parquet",
    log:
        "results/logs/interplay/{sweep}/{point}.log",
    wildcard_constraints:
        sweep=interplay_choice(),
    conda:
        "../envs/lga.yaml"
    resources:
        mem_mb=2000,
        runtime=30,
    params:
        scene=lambda wildcards: INTERPLAY[wildcards.sweep].scene,
        values=lambda wildcards: INTERPLAY[wildcards.sweep].params(wildcards.point),
        point_values=lambda wildcards: INTERPLAY[wildcards.sweep].points[
            wildcards.point
        ],
        point="{point}",
        steps=lambda wildcards: INTERPLAY[wildcards.sweep].steps,
        seeds=lambda wildcards: INTERPLAY[wildcards.sweep].seeds,
        master_seed=config["master_seed"],
        model=lambda wildcards: scene_model(INTERPLAY[wildcards.sweep].scene),
        measure=INTERPLAY_MEASURE,
    script:
        "../scripts/interplay_point.py"


# The tables of every interplay sweep in one job: per sweep its runs, statistics and
# event-triggered profiles.
rule interplay_table:
    input:
        runs=interplay_point_files("interplay_runs"),
        events=interplay_point_files("interplay_events"),
        profiles=interplay_point_files("interplay_profiles"),
    output:
        [path for s in interplay_present() for path in interplay_tables(s).values()],
    log:
        "results/logs/interplay/tables.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    params:
        sweeps={
            name: {
                "points": list(INTERPLAY[name].points),
                "axes": list(INTERPLAY[name].axes),
                "steps": INTERPLAY[name].steps,
                "tables": interplay_tables(name),
                "expect": sweep_expectation(INTERPLAY[name], config["master_seed"]),
            }
            for name in interplay_present()
        },
        measure=INTERPLAY_MEASURE,
        confidence=config["confidence"],
        n_resamples=config["bootstrap_resamples"],
        seed=config["master_seed"],
    script:
        "../scripts/interplay_table.py"


# rho_c of the interplay silo against landing, g and p, from the clog records of the rho_c
# sweeps pooled per (landing, g, p): a run is jammed if it clogs at least once.
rule interplay_rhoc:
    input:
        avalanches=[
            point_file(sweep, point, "avalanches")
            for sweep, point, _ in interplay_rhoc_runs()
        ],
    output:
        interplay_rhoc_table(),
    log:
        f"results/logs/interplay/{INTERPLAY_RHOC}_rhoc.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    params:
        runs=interplay_rhoc_runs(),
        seeds={name: SWEEPS[name].seeds for name in interplay_rhoc_present()},
        expect={
            name: sweep_expectation(SWEEPS[name], config["master_seed"])
            for name in interplay_rhoc_present()
        },
        confidence=config["confidence"],
        n_resamples=config["bootstrap_resamples"],
        seed=config["master_seed"],
    script:
        "../scripts/interplay_rhoc.py"


rule fig24:
    input:
        **interplay_tables(INTERPLAY_SWEEPS["density"]),
        params=interplay_tables(INTERPLAY_SWEEPS["params"])["stats"],
        p=interplay_tables(INTERPLAY_SWEEPS["p"])["stats"],
        rhoc=interplay_rhoc_table(),
    output:
        png=report(
            "results/figures/fig24.png",
            caption="../report/fig24.rst",
            category="Beyond the paper",
        ),
        pdf="results/figures/fig24.pdf",
    log:
        "results/logs/figures/fig24.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    params:
        measure=INTERPLAY_MEASURE,
        wave_speed=PIPE_WAVE_SPEED,
        confidence=config["confidence"],
    script:
        "../scripts/interplay_fig24.py"
