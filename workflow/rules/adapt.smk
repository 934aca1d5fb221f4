# Adaptive sweeps (sweep key `adapt`, docs/adaptive.md): one checkpoint per round, never per
# run. Round r's plan (checkpoint adapt_plan) fits every slice on the runs so far, decides which
# slices stay open and places their new runs, split into a few jobs; adapt_simulate runs one
# job (many runs in one process); adapt_final follows the plans (helpers in adapt_common.smk)
# to the one that ends the rounds and writes the sweep's tables. A plan is not remade when only
# the target or max_runs changes: the rounds already run are kept and the next round continues.


checkpoint adapt_plan:
    input:
        unpack(adapt_plan_inputs),
    output:
        plan="results/sweeps/{sweep}/rounds/plan{r}.json",
        data="results/sweeps/{sweep}/rounds/data{r}.parquet",
    log:
        "results/logs/adapt/{sweep}/plan{r}.log",
    wildcard_constraints:
        sweep=adapt_choice(),
        r=r"\d+",
    conda:
        "../envs/lga.yaml"
    params:
        sweep="{sweep}",
        placement=adapt_placement,
        confidence=config["confidence"],
        file=lambda wildcards: ADAPTIVE[wildcards.sweep].file,
    script:
        "../scripts/adapt_plan.py"


rule adapt_simulate:
    input:
        plan="results/sweeps/{sweep}/rounds/plan{r}.json",
    output:
        directory("results/sweeps/{sweep}/rounds/r{r}/job{j}"),
    log:
        "results/logs/adapt/{sweep}/r{r}_job{j}.log",
    wildcard_constraints:
        sweep=adapt_choice(),
        r=r"\d+",
        j=r"\d+",
    group:
        "adapt"
    conda:
        "../envs/lga.yaml"
    threads: 1
    resources:
        mem_mb=config["sim_resources"]["mem_mb"],
        runtime=config["sim_resources"]["runtime"],
    params:
        options=adapt_run_options,
        outputs=lambda wildcards: ",".join(ADAPTIVE[wildcards.sweep].outputs),
    shell:
        "python -m lga.adapt run --plan {input.plan} --job {wildcards.j} --root {output}"
        " --options {params.options} --outputs {params.outputs} > {log} 2>&1"


# The final tables are made under a folder named by the stopping settings (target, max_runs):
# a changed target is a missing output, which makes Snakemake follow the plans again (a job whose
# inputs wait on a checkpoint is not rerun for changed params alone: Snakemake 9 then reports
# "Nothing to be done"); adapt_publish copies them to the sweep's folder.
rule adapt_final:
    input:
        unpack(adapt_final_inputs),
    output:
        summary="results/sweeps/{sweep}/rounds/final_{settings}/summary.parquet",
        critical="results/sweeps/{sweep}/rounds/final_{settings}/critical.parquet",
        rounds="results/sweeps/{sweep}/rounds/final_{settings}/rounds.parquet",
    log:
        "results/logs/adapt/{sweep}/final_{settings}.log",
    wildcard_constraints:
        sweep=adapt_choice(),
        settings=r"[^/]+",
    conda:
        "../envs/lga.yaml"
    params:
        sweep="{sweep}",
        settings=lambda wildcards: ADAPTIVE[wildcards.sweep].adapt.settings(),
        placement=adapt_placement,
        slices=lambda wildcards: list(ADAPTIVE[wildcards.sweep].points),
        axes=lambda wildcards: list(ADAPTIVE[wildcards.sweep].axes),
        confidence=config["confidence"],
        n_resamples=config["bootstrap_resamples"],
        seed=config["master_seed"],
    script:
        "../scripts/adapt_final.py"


rule adapt_publish:
    input:
        lambda wildcards: adapt_final_file(wildcards.sweep, wildcards.table),
    output:
        "results/sweeps/{sweep}/{table}.parquet",
    log:
        "results/logs/adapt/{sweep}/publish_{table}.log",
    wildcard_constraints:
        sweep=adapt_choice(),
        table="summary|critical|rounds",
    conda:
        "../envs/lga.yaml"
    shell:
        "cp {input} {output} 2> {log}"


ruleorder: adapt_publish > aggregate
ruleorder: adapt_publish > critical


rule adapt_figure:
    input:
        critical="results/sweeps/{sweep}/critical.parquet",
        rounds="results/sweeps/{sweep}/rounds.parquet",
        summary="results/sweeps/{sweep}/summary.parquet",
        compare=lambda wildcards: adapt_compare(wildcards.sweep),
    output:
        png="results/figures/adapt_{sweep}.png",
        pdf="results/figures/adapt_{sweep}.pdf",
    log:
        "results/logs/figures/adapt_{sweep}.log",
    wildcard_constraints:
        sweep=adapt_choice(),
    conda:
        "../envs/lga.yaml"
    params:
        sweep="{sweep}",
        axis=lambda wildcards: ADAPTIVE[wildcards.sweep].adapt.axis,
        compare=lambda wildcards: ADAPTIVE[wildcards.sweep].adapt.compare,
    script:
        "../scripts/adapt_figure.py"
