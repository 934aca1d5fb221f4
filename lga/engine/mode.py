"""Which compiled form of the kernel the runs use, set by ``$LGA_KERNEL`` (docs/performance.md).

``specialised`` (the default) compiles :func:`lga.engine.kernels.run` for each rule set with its flags
as constants: faster steps, one compile and one cache entry per rule set. ``shared`` runs every
rule set on one compiled kernel that tests the flags: one compile serves them all (the test
suite's choice). ``auto`` takes the specialised kernel for a run of at least
:data:`AUTO_SITE_UPDATES` site updates (replicas x steps x cells) and the shared one for any
smaller run: a compile per rule set pays only where the steps are many (the workflow's choice,
docs/performance.md). The same source: the runs are the same bit for bit. This module imports
nothing heavy, so that the workflow can set the mode at parse time (config key ``kernel``).
"""

from __future__ import annotations

import os

KERNELS = ("specialised", "shared", "auto")
#: ``auto``: the smallest run (replicas x steps x cells) that gets the specialised kernel: from
#: there on its faster steps repay a compile per rule set. The discharge silos (10 runs x 6000
#: steps of 800 x 240-560 cells, 1.2-2.7e10) are above it; a 200 x 26 jam of 4 x 150,000 steps
#: (3e9) and a pipe point (2e8) are below it, no slower on the shared kernel. The measurements
#: behind the choice are in docs/performance.md.
AUTO_SITE_UPDATES = 10**10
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


def resolve(mode: str, site_updates: int) -> str:
    """The kernel (``specialised`` or ``shared``) a run of ``site_updates`` site updates uses
    under ``mode`` (one of :data:`KERNELS`): ``auto`` picks by :data:`AUTO_SITE_UPDATES`."""
    if check(mode) != "auto":
        return mode
    return "specialised" if site_updates >= AUTO_SITE_UPDATES else "shared"
