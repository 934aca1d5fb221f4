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


def check(mode: str, name: str = "kernel") -> str:
    """``mode`` if it is one of :data:`KERNELS`, else a ValueError naming ``name``."""
    if mode not in KERNELS:
        raise ValueError(f"{name} must be one of {', '.join(KERNELS)}, got {mode!r}")
    return mode


def kernel_mode(kernel: str | None = None) -> str:
    """The kernel runs use (:data:`KERNELS`): ``kernel`` if given, else ``$LGA_KERNEL``, by
    default "specialised"."""
    if kernel is not None:
        return check(kernel)
    return check(os.environ.get(VARIABLE, "specialised"), VARIABLE)


def set_kernel_mode(mode: str | None) -> None:
    """Set ``$LGA_KERNEL`` for this process and the ones it starts; ``None`` leaves it alone."""
    if mode is not None:
        os.environ[VARIABLE] = check(mode)
