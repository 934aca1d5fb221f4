# Simulation jobs. A sweep runs its points in chunks (lga.sweeps.jobs.chunks, sweep key
# `points_per_job`): one job per chunk runs every seed of each of its points in one process
# (`lga batch`), writing each point's files as `lga run` would. A sweep with one
# point per job gets one rule with a `{point}` wildcard that runs `lga run`; a chunked sweep
# gets one rule per chunk, its outputs the files of the chunk's points (an output list cannot
# hold a wildcard that differs between its files). A killed chunk job reruns whole.
# A sweep run with chunk manifests (key `manifests`: large sweeps, common.smk uses_manifests)
# gets one rule with a `{chunk}` wildcard whose output is the chunk's manifest only; its job
# (workflow/scripts/simulate_chunk.py, lga.sweeps.batch.run_chunk) writes the same per-point files
# plus a record of each point, and on a rerun simulates only the points whose files are
# missing or whose parameters changed. Points are assigned to chunks by a hash of their names.
# SWEEPS holds the expanded sweeps (lga.sweeps.spec.Sweep): points, canonical values, run options.
# The pipe sweeps of MEASURED_IN_MEMORY have no jobs here (rules/discharge.smk runs them).
# `model` (unused by the command) ties each job to the package's scene defaults, so that a
# changed default (a parameter the sweep does not set) reruns the job.


for sweep_name, sweep in SWEEPS.items():
    if sweep_name in MEASURED_IN_MEMORY:
        continue  # simulated (and summarised) by their in-memory jobs, rules/discharge.smk
    if uses_manifests(sweep_name):

        rule:
            name:
                f"simulate_{sweep_name}"
            output:
                "results/sweeps/{sweep}/chunks/{chunk}.json",
            log:
                "results/logs/simulate/{sweep}/{chunk}.log",
            wildcard_constraints:
                sweep=sweep_name,
                chunk="chunk[0-9]+",
            group:
                "sims"
            conda:
                "../envs/lga.yaml"
            threads: config["threads"]
            resources:
                mem_mb=sim_resource(sweep_name, "mem_mb"),
                runtime=sim_resource(sweep_name, "runtime"),
            params:
                sweep=sweep_name,
                scene=sweep.scene,
                fixed=sweep.fixed,
                points=chunk_points,
                outputs=sweep.outputs,
                seeds=sweep.seeds,
                steps=sweep.steps,
                record_every=sweep.record_every,
                snapshot_every=sweep.snapshot_every,
                quiet_steps=sweep.quiet_steps,
                precision_bits=sweep.precision_bits,
                master_seed=config["master_seed"],
                model=scene_model(sweep.scene),
                root=f"results/sweeps/{sweep_name}",
            script:
                "../scripts/simulate_chunk.py"

    elif points_per_job(sweep) == 1:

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
                model=scene_model(sweep.scene),
            shell:
                "lga run {params.scene} {params.sets} --seeds {params.seeds}"
                " --steps {params.steps} --master-seed {params.master_seed}"
                " --record-every {params.record_every} --quiet-steps {params.quiet_steps}"
                " --precision-bits {params.precision_bits} --threads {threads} --no-progress"
                " {params.outputs} > {log} 2>&1"

    else:
        for index, (start, stop) in enumerate(sim_chunks(sweep_name)):

            rule:
                name:
                    f"simulate_{sweep_name}_chunk{index}"
                output:
                    chunk_outputs(sweep_name, start, stop),
                log:
                    f"results/logs/simulate/{sweep_name}/chunk{index}.log",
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
                    args=chunk_args(sweep_name),
                    slice=f"{start}:{stop}",
                    seeds=seed_range(sweep.seeds),
                    steps=sweep.steps,
                    record_every=sweep.record_every,
                    snapshot_every=sweep.snapshot_every,
                    quiet_steps=sweep.quiet_steps,
                    precision_bits=sweep.precision_bits,
                    master_seed=config["master_seed"],
                    model=scene_model(sweep.scene),
                    root=lambda wildcards, output: os.path.dirname(
                        os.path.dirname(output[0])
                    ),
                shell:
                    "lga batch {params.scene} {params.args} --slice {params.slice}"
                    " --seeds {params.seeds} --steps {params.steps}"
                    " --master-seed {params.master_seed} --record-every {params.record_every}"
                    " --every {params.snapshot_every} --quiet-steps {params.quiet_steps}"
                    " --precision-bits {params.precision_bits} --threads {threads}"
                    " --root {params.root} > {log} 2>&1"
