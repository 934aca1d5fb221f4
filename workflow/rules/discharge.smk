# Beyond the paper, part 2: discharge against outlet width and fill height (Fig. 16), the pipe's
# flux-density relation and kinematic waves (Fig. 17), the spectrum exponent map and the
# conditions for waves (Fig. 18). The hopper sweeps are simulated by simulate.smk (trace); the
# pipe sweeps are simulated here only, a few points per job, measuring flux and waves in memory
# (lga.studies.pipe, workflow/scripts/kinematic_point.py), since their space-time diagrams are too
# large to keep; the same jobs write the points' run summaries (simulate.smk skips these sweeps).

# Tables, sweeps and helpers of these rules: workflow/rules/common.smk (discharge section);
# their measurement settings: config `studies/discharge` and `studies/kinematic`.


for role, sweep_name in DISCHARGE_SWEEPS.items():
    if sweep_name not in SWEEPS:
        continue

    rule:
        name:
            f"discharge_{role}_table"
        input:
            lambda wildcards, sweep_name=sweep_name: sweep_files(sweep_name, "trace"),
        output:
            **discharge_tables(sweep_name),
        log:
            f"results/logs/discharge/{sweep_name}.log",
        localrule: True
        conda:
            "../envs/lga.yaml"
        params:
            points=list(SWEEPS[sweep_name].points),
            axes=list(SWEEPS[sweep_name].axes),
            confidence=config["confidence"],
            n_resamples=config["bootstrap_resamples"],
            seed=config["master_seed"],
            max_width=BEVERLOO_MAX_WIDTH,
            expect=sweep_expectation(SWEEPS[sweep_name], config["master_seed"]),
        script:
            "../scripts/discharge_stats.py"


for role, sweep_name in KINEMATIC_SWEEPS.items():
    if sweep_name not in SWEEPS:
        continue

    rule:
        name:
            f"kinematic_{role}_table"
        input:
            lambda wildcards, sweep_name=sweep_name: [
                f"results/sweeps/{sweep_name}/{point}/kinematic.parquet"
                for point in SWEEPS[sweep_name].points
            ],
        output:
            **kinematic_tables(sweep_name),
        log:
            f"results/logs/kinematic/{sweep_name}.log",
        localrule: True
        conda:
            "../envs/lga.yaml"
        params:
            points=list(SWEEPS[sweep_name].points),
            axes=list(SWEEPS[sweep_name].axes),
            confidence=config["confidence"],
            n_resamples=config["bootstrap_resamples"],
            seed=config["master_seed"],
            coherence_min=COHERENCE_MIN,
            expect=sweep_expectation(SWEEPS[sweep_name], config["master_seed"]),
        script:
            "../scripts/kinematic_table.py"


for sweep_name in present(KINEMATIC_SWEEPS.values()):
    for index, points in enumerate(kinematic_chunks(sweep_name)):

        rule:
            name:
                f"measure_{sweep_name}_chunk{index}"
            output:
                kinematic=[
                    f"results/sweeps/{sweep_name}/{point}/kinematic.parquet"
                    for point in points
                ],
                summary=[
                    f"results/sweeps/{sweep_name}/{point}/summary.parquet"
                    for point in points
                ],
            log:
                f"results/logs/kinematic/{sweep_name}/chunk{index}.log",
            group:
                "sims"
            conda:
                "../envs/lga.yaml"
            resources:
                mem_mb=2000,
                runtime=30,
            params:
                scene=SWEEPS[sweep_name].scene,
                model=scene_model(SWEEPS[sweep_name].scene),
                points=points,
                values={point: SWEEPS[sweep_name].params(point) for point in points},
                point_values={
                    point: SWEEPS[sweep_name].points[point] for point in points
                },
                run=kinematic_run(sweep_name),
            script:
                "../scripts/kinematic_point.py"


rule fig16:
    input:
        width=f"results/sweeps/{DISCHARGE_SWEEPS['width']}/discharge.parquet",
        runs=f"results/sweeps/{DISCHARGE_SWEEPS['width']}/discharge_runs.parquet",
        fit=f"results/sweeps/{DISCHARGE_SWEEPS['width']}/beverloo.parquet",
        walls=f"results/sweeps/{DISCHARGE_SWEEPS['walls']}/discharge.parquet",
        height=f"results/sweeps/{DISCHARGE_SWEEPS['height']}/discharge.parquet",
    output:
        png=report(
            "results/figures/fig16.png",
            caption="../report/fig16.rst",
            category="Beyond the paper",
        ),
        pdf="results/figures/fig16.pdf",
    log:
        "results/logs/figures/fig16.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    params:
        confidence=config["confidence"],
    script:
        "../scripts/discharge_fig16.py"


rule fig17:
    input:
        stats=f"results/sweeps/{KINEMATIC_SWEEPS['density']}/kinematic.parquet",
        fit=f"results/sweeps/{KINEMATIC_SWEEPS['density']}/flux_fit.parquet",
        compare=f"results/sweeps/{KINEMATIC_SWEEPS['density']}/kinematic_compare.parquet",
    output:
        png=report(
            "results/figures/fig17.png",
            caption="../report/fig17.rst",
            category="Beyond the paper",
        ),
        pdf="results/figures/fig17.pdf",
    log:
        "results/logs/figures/fig17.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    params:
        confidence=config["confidence"],
    script:
        "../scripts/kinematic_fig17.py"


rule fig18:
    input:
        grid=f"results/sweeps/{KINEMATIC_SWEEPS['map']}/kinematic.parquet",
        checks=f"results/sweeps/{KINEMATIC_SWEEPS['checks']}/kinematic.parquet",
    output:
        png=report(
            "results/figures/fig18.png",
            caption="../report/fig18.rst",
            category="Beyond the paper",
        ),
        pdf="results/figures/fig18.pdf",
    log:
        "results/logs/figures/fig18.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    params:
        confidence=config["confidence"],
        coherence_min=COHERENCE_MIN,
    script:
        "../scripts/kinematic_fig18.py"


# Fig. 20: plugs and gaps of the pipe's waves, and c against g and p.
rule fig20:
    input:
        stats=f"results/sweeps/{KINEMATIC_SWEEPS['density']}/kinematic.parquet",
        fit=f"results/sweeps/{KINEMATIC_SWEEPS['density']}/flux_fit.parquet",
        gp=f"results/sweeps/{KINEMATIC_SWEEPS['gp']}/kinematic.parquet",
    output:
        png=report(
            "results/figures/fig20.png",
            caption="../report/fig20.rst",
            category="Beyond the paper",
        ),
        pdf="results/figures/fig20.pdf",
    log:
        "results/logs/figures/fig20.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    params:
        confidence=config["confidence"],
        gp_density=lambda wildcards: SWEEPS[KINEMATIC_SWEEPS["gp"]].params(
            next(iter(SWEEPS[KINEMATIC_SWEEPS["gp"]].points))
        )["density"],
    script:
        "../scripts/kinematic_fig20.py"
