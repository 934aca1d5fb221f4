"""Exit 0 if the installed distribution satisfies a pip requirement, 1 if not.

    python .ci/slurm/plugin_installed.py "snakemake-executor-plugin-slurm==2.8.0"

Used by `.ci/slurm.sh install` to skip `pip install` when the plugin is already there.
"""

import sys
from importlib.metadata import PackageNotFoundError, version

from packaging.requirements import Requirement


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print("usage: plugin_installed.py REQUIREMENT", file=sys.stderr)
        return 2
    req = Requirement(argv[0])
    try:
        installed = version(req.name)
    except PackageNotFoundError:
        return 1
    return 0 if req.specifier.contains(installed, prereleases=True) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
