"""The pipe's measurement protocol (docs/validation.md): the settings with which every pipe
run's space-time diagram is measured, shared by :mod:`lga.analysis.plugs`,
:func:`lga.studies.pipe.pipe_wave_summary`, the workflow and the tests.

Numbers are in steps, rows and cycles per step; nothing is imported.
"""

from __future__ import annotations

__all__ = [
    "PIPE_BLOCK",
    "PIPE_COHERENCE_LAG",
    "PIPE_FIT",
    "PIPE_NPERSEG",
    "PIPE_SEGMENT",
    "PIPE_SKIP",
]

#: steps of each block mean: removes the free-falling movers (1 row per step, so they cross a
#: block's 20 rows) and keeps the slow shocks (about 0.1 rows per step)
PIPE_BLOCK = 20
#: initial steps left out (the fill relaxes from its random start)
PIPE_SKIP = 500
#: lag of the coherence (steps)
PIPE_COHERENCE_LAG = 500
#: spectrum of the density of rows 95-104, Welch segments of 2048 steps, fitted over
#: 5 / 2048 <= f <= 0.05 cycles per step: above the leakage-biased lowest bins, below the
#: frequencies where a 10-row segment averages a shock's passage out
PIPE_SEGMENT = slice(95, 105)
PIPE_NPERSEG = 2048
PIPE_FIT = (5 / 2048, 0.05)
