"""Print how long each SLURM job queued and ran, from `squeue` lines on stdin.

    squeue -h -t all -j IDS -o '%i|%T|%V|%S|%e|%k' | python .ci/slurm/job_times.py

Each line is `id|state|submit|start|end|comment` with ISO times (a field that is not a time, such
as `N/A`, gives `nan`). Writes one line per job and the means to stderr, like the rest of
`.ci/slurm.sh`'s log.
"""

import sys
from datetime import datetime


def when(field: str) -> datetime | None:
    return datetime.fromisoformat(field) if field[:1].isdigit() else None


def seconds(a: datetime | None, b: datetime | None) -> float:
    return (b - a).total_seconds() if a and b else float("nan")


def main(lines: list[str]) -> int:
    rows = [line.strip().split("|") for line in lines if line.strip()]
    queued, ran = [], []
    for job, state, submit, start, end, comment in sorted(rows, key=lambda row: int(row[0])):
        a, b, c = when(submit), when(start), when(end)
        qs, rs = seconds(a, b), seconds(b, c)
        queued.append(qs)
        ran.append(rs)
        print(
            f"    job {job:>5} {state:<10} queued {qs:4.0f}s ran {rs:4.0f}s  {comment}",
            file=sys.stderr,
        )
    if ran:
        print(
            f"    mean queued {sum(queued) / len(queued):.1f}s, "
            f"mean ran {sum(ran) / len(ran):.1f}s over {len(ran)} jobs",
            file=sys.stderr,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.stdin.readlines()))
