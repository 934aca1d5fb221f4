# Per-sweep tables: all summaries, per-point statistics, critical density and peak flow, and
# the density-wave numbers of sweeps with space-time output. The summaries of a sweep run with
# chunk manifests are found through its manifests (the aggregate job's inputs).
# Every script that reads per-point files gets the param `expect` (point_expect): what each
# point stands for, against which it checks each file's metadata (lga.sweeps.points).


def point_expect(sweep):
    """What the points of a sweep (lga.sweeps.spec.Sweep) stand for: scene, fixed parameters,
    every point's axis values (the sweep's own mapping, not a copy: a 100,000-point sweep adds
    nothing to the dry run), seeds, steps and the master seed."""
    return {
        "scene": sweep.scene,
        "fixed": sweep.fixed,
        "points": sweep.points,
        "seeds": sweep.seeds,
        "steps": sweep.steps,
        "master_seed": config["master_seed"],
    }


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
        expect=lambda wildcards: point_expect(SWEEPS[wildcards.sweep]),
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
        expect=lambda wildcards: point_expect(SWEEPS[wildcards.sweep]),
    script:
        "../scripts/waves.py"
