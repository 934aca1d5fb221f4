"""Compare two results/ trees: the local run's (reference) and the SLURM run's.

    python .ci/slurm/compare_results.py REF/results NEW/results "*.parquet [GLOB...]" [subset]

The files whose name matches one of the blank-separated globs, anywhere under each tree except
`benchmarks/`, must be the same set; with `subset` (the SLURM run made some targets of a full
local run) every file of the SLURM run must be in the reference, not the other way round. A `.parquet` file is compared as a pandas table (the same
columns in the same order, the same dtypes, exactly the same values and index) and by its schema
metadata other than the `pandas` key (e.g. `lga`); any other file byte for byte. Prints every
difference to stderr and exits 1 if there is one, or if no file matched at all.
"""

import fnmatch
import sys
from pathlib import Path

DETAIL_LINES = 6  # lines of pandas' explanation shown per differing table


def wanted(root: Path, globs: list[str]) -> set[Path]:
    """Paths relative to root of the files to compare (results/benchmarks/ is never compared)."""
    if not root.is_dir():
        return set()
    return {
        p.relative_to(root)
        for p in root.rglob("*")
        if p.is_file()
        and p.relative_to(root).parts[0] != "benchmarks"
        and any(fnmatch.fnmatch(p.name, g) for g in globs)
    }


def compare_parquet(x: Path, y: Path, name: str) -> list[str]:
    """[] if the two tables and their metadata are equal, else what differs (first line) and
    the first lines of pandas' explanation."""
    import pandas as pd
    import pyarrow.parquet as pq
    from pandas.testing import assert_frame_equal

    dx, dy = pd.read_parquet(x), pd.read_parquet(y)
    if list(dx.columns) != list(dy.columns) or not dx.dtypes.equals(dy.dtypes):
        return [f"columns or dtypes differ: {name}"]
    try:
        assert_frame_equal(dx, dy, check_exact=True)
    except AssertionError as err:
        if dx.shape != dy.shape:
            what = f"shape {dx.shape} vs {dy.shape}"
        else:
            cols = [str(c) for c in dx.columns if not dx[c].equals(dy[c])]
            what = "columns " + ", ".join(cols) if cols else "index"
        detail = [line for line in str(err).splitlines() if line.strip()][:DETAIL_LINES]
        return [f"tables differ: {name} ({what})"] + ["    " + line for line in detail]
    mx = {k: v for k, v in (pq.read_schema(x).metadata or {}).items() if k != b"pandas"}
    my = {k: v for k, v in (pq.read_schema(y).metadata or {}).items() if k != b"pandas"}
    if mx != my:
        return [f"schema metadata differs: {name}"]
    return []


def main(argv: list[str]) -> int:
    if len(argv) not in (3, 4) or (len(argv) == 4 and argv[3] != "subset"):
        print("usage: compare_results.py REF_RESULTS NEW_RESULTS GLOBS [subset]", file=sys.stderr)
        return 2
    ref, new, globs = Path(argv[0]), Path(argv[1]), argv[2].split()
    subset = len(argv) == 4
    fa, fb = wanted(ref, globs), wanted(new, globs)
    # one entry per difference: its lines (a headline, then any explanation)
    missing = [] if subset else sorted(fa - fb)
    bad = [[f"missing in the SLURM run: results/{rel}"] for rel in missing]
    bad += [[f"only in the SLURM run: results/{rel}"] for rel in sorted(fb - fa)]
    common = sorted(fa & fb)
    for rel in common:
        x, y = ref / rel, new / rel
        if rel.suffix == ".parquet":
            lines = compare_parquet(x, y, f"results/{rel}")
            if lines:
                bad.append(lines)
        elif x.read_bytes() != y.read_bytes():
            bad.append([f"bytes differ: results/{rel}"])
    for lines in bad:
        for line in lines:
            print("    " + line, file=sys.stderr)
    if not common:
        print(f"    no file matching {globs} under {ref} to compare", file=sys.stderr)
        return 1
    print(
        f"    compared {len(common)} files ({' '.join(globs)}): {len(bad)} differences",
        file=sys.stderr,
    )
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
