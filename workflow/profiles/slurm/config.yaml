# Snakemake profile for running the workflow on a SLURM cluster:
#     snakemake --profile workflow/profiles/slurm [--configfile ...] [targets]
# Needs `pip install snakemake-executor-plugin-slurm` (or `pip install -e .[slurm]`).
# Snakemake itself runs on the login node and submits every job (or group of jobs) with
# sbatch; the rules that say `localrule: True` (aggregation, figures) run on the login node.
# The rules are not changed: only the resources below are added. See docs/cluster.md.
# CI checks this file unchanged on a single-node localhost cluster (.ci/slurm.sh).

executor: slurm                 # submit jobs with sbatch (snakemake-executor-plugin-slurm)
jobs: 50                        # at most this many SLURM jobs queued or running at once
latency-wait: 60                # seconds to wait for a job's outputs to show up on the shared
                                #   filesystem of the login node after the job ended
retries: 1                      # resubmit a failed job once (node failure, preemption)
rerun-incomplete: true          # redo outputs left incomplete by a killed job
printshellcmds: true            # show the command of every job in the log
show-failed-logs: true          # print the log of a failed job

# cores: 32                     # at most this many CPUs per SLURM job: caps a rule's threads and
                                #   how many grouped jobs run side by side in one SLURM job
                                #   (the rest run one after the other in the same job). Set it
                                #   to the CPUs of one node of your partition; unset = no cap.

default-resources:              # resources of each job unless its rule sets them
  # slurm_partition: "compute"  # partition (sbatch -p); unset = the cluster's default partition
                                #   (marked * in `sinfo`); or pass on the command line
                                #   --default-resources slurm_partition=NAME
  # slurm_account: "myproject"  # account (sbatch -A); unset = guessed from sacct, or none on a
                                #   cluster without accounting; most real clusters require one
  mem_mb: 2000                  # memory per job in MB (sbatch --mem); a group job asks for the
                                #   sum over the jobs that run side by side
  runtime: 60                   # wall-clock limit per job in minutes (sbatch -t); a group job
                                #   asks for the sum over the jobs that run one after another
  # slurm_extra: "'--qos=normal'"  # any other sbatch options, quoted twice like this
                                # CPUs per job (sbatch --cpus-per-task) = the rule's `threads:`

group-components:               # batch small jobs: N jobs of one group share one SLURM job
  - sims=5                      # 5 simulation jobs (`group: "sims"`) per SLURM job; each of
                                #   them runs a chunk of sweep points (sweep key
                                #   `points_per_job`). Every SLURM job costs seconds of
                                #   scheduling and start-up, so raise this for many short jobs
                                # An adaptive sweep (sweep key `adapt`, group "adapt") is one
                                #   job that runs all its rounds, each round's runs on the
                                #   job's `threads` worker processes (raise them with
                                #   --set-threads adapt_sweep=N): no SLURM job per round

slurm-status-command: squeue    # poll job states with squeue, not sacct: works without an
                                #   accounting database (slurmdbd). Needs MinJobAge >= 3 x the
                                #   value below (`scontrol show config | grep MinJobAge`; the
                                #   SLURM default is 300), else the plugin goes back to sacct.
                                #   With accounting, `sacct` also reports why a job failed.
slurm-init-seconds-before-status-checks: 2  # first poll 2 s after a job (plugin default: 40);
                                #   each poll that finds no finished job waits 10 s longer,
                                #   up to 180 s, so a long run polls rarely
