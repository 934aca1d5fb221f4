"""The test suite runs on the shared kernel (one compile for every rule set; ``LGA_KERNEL``,
:mod:`lga.engine.mode`), also in the workflow jobs it starts, which inherit the environment.
Runs are the same on the specialised kernel, the engine's default: ``tests/test_fixed_rules.py``.
"""

import os

os.environ.setdefault("LGA_KERNEL", "shared")
