# One job per sweep point runs every seed of the point through `lga run`.
# A rule per sweep because sweeps write different sets of files (the sweep's `outputs`).
# SWEEPS holds the expanded sweeps (lga.sweep.Sweep): points, canonical values, run options.


for sweep_name, sweep in SWEEPS.items():

    rule:
        name:
            f"simulate_{sweep_name}"
        output:
            **sim_outputs(sweep_name),
        log:
            "results/logs/simulate/{sweep}/{point}.log",
        wildcard_constraints:
            sweep=sweep_name,
        group:
            "sims"
        conda:
            "../envs/lga.yaml"
        threads: config["threads"]
        resources:
            mem_mb=sim_resource(sweep_name, "mem_mb"),
            runtime=sim_resource(sweep_name, "runtime"),
        params:
            scene=sweep.scene,
            sets=sim_set_args,
            seeds=seed_range(sweep.seeds),
            steps=sweep.steps,
            record_every=sweep.record_every,
            quiet_steps=sweep.quiet_steps,
            precision_bits=sweep.precision_bits,
            master_seed=config["master_seed"],
            outputs=sim_output_args,
        shell:
            "lga run {params.scene} {params.sets} --seeds {params.seeds}"
            " --steps {params.steps} --master-seed {params.master_seed}"
            " --record-every {params.record_every} --quiet-steps {params.quiet_steps}"
            " --precision-bits {params.precision_bits} --threads {threads} --no-progress"
            " {params.outputs} > {log} 2>&1"
