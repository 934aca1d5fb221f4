"""One Numba cache for the whole suite.

The tests that start workflows (`snakemake` subprocesses) give their jobs the repository's
``.numba_cache``, as ``.ci/run`` and the Snakefile do; the tests that call the engine in this
process use the same folder, so a cold suite compiles the kernel once, not once per cache.
Set before any test module imports Numba (which reads the variable when it is imported).
"""

import os
from pathlib import Path

os.environ.setdefault("NUMBA_CACHE_DIR", str(Path(__file__).resolve().parents[1] / ".numba_cache"))
