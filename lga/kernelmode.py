"""Which compiled form of the kernel the runs use, set by ``$LGA_KERNEL`` (docs/performance.md).

``specialised`` (the default) compiles :func:`lga.kernels.run` for each rule set with its flags
as constants: faster steps, one compile and one cache entry per rule set. ``shared`` runs every
rule set on one compiled kernel that tests the flags: one compile serves them all (the test
suite's choice). The same source: the runs are the same bit for bit. This module imports
nothing heavy, so that the workflow can set the mode at parse time (config key ``kernel``).
"""

from __future__ import annotations

import os

KERNELS = ("specialised", "shared")
VARIABLE = "LGA_KERNEL"


def kernel_mode() -> str:
    """The kernel runs use (:data:`KERNELS`): ``$LGA_KERNEL``, by default "specialised"."""
    mode = os.environ.get(VARIABLE, "specialised")
    if mode not in KERNELS:
        raise ValueError(f"{VARIABLE} must be one of {', '.join(KERNELS)}, got {mode!r}")
    return mode


def set_kernel_mode(mode: str | None) -> None:
    """Set ``$LGA_KERNEL`` for this process and the ones it starts; ``None`` leaves it alone."""
    if mode is None:
        return
    if mode not in KERNELS:
        raise ValueError(f"kernel must be one of {', '.join(KERNELS)}, got {mode!r}")
    os.environ[VARIABLE] = mode
