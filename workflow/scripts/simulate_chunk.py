"""One chunk of a sweep run with manifests (sweep key `manifests`): its points' files, each
point's record and the chunk's manifest, through lga.sweeps.batch.run_chunk. The points come in the
job's params (no command line, whatever the chunk's size)."""

import sys

from lga.sweeps.batch import run_chunk

if __name__ == "__main__":
    # `snakemake` is defined by Snakemake's script directive.
    smk = snakemake  # noqa: F821
    with open(smk.log[0], "w") as log:
        try:
            run_chunk(
                scene=smk.params.scene,
                fixed=smk.params.fixed,
                points=smk.params.points,
                outputs=smk.params.outputs,
                seeds=smk.params.seeds,
                steps=smk.params.steps,
                master_seed=smk.params.master_seed,
                precision_bits=smk.params.precision_bits,
                record_every=smk.params.record_every,
                snapshot_every=smk.params.snapshot_every,
                quiet_steps=smk.params.quiet_steps,
                model=smk.params.model,
                root=smk.params.root,
                manifest=smk.output[0],
                sweep=smk.params.sweep,
                threads=smk.threads,
                out=log,
            )
        except KeyboardInterrupt:
            # every point's files and record are complete or absent (atomic writes, the
            # record last): a rerun keeps the finished points
            print("interrupted", file=log)
            sys.exit(130)
        except Exception as err:
            print(f"error: {err}", file=log)
            raise
