"""Progress display of long runs (the command line's bar); the engine only calls a callback."""

from __future__ import annotations

import sys


class ProgressBar:
    """A one-line progress bar on stderr, the ``progress`` callback of :func:`lga.engine.simulate`.

    Called with (steps done, replicas stopped early); ends its line once every step is done or
    every replica has stopped.
    """

    def __init__(self, steps: int, replicas: int, width: int = 30, stream=None):
        self.steps = steps
        self.replicas = replicas
        self.width = width
        self.stream = stream if stream is not None else sys.stderr

    def __call__(self, done: int, stopped: int) -> None:
        n = int(self.width * done / max(self.steps, 1))
        bar = "#" * n + "-" * (self.width - n)
        end = "\n" if done >= self.steps or stopped >= self.replicas else ""
        self.stream.write(
            f"\r[{bar}] {done}/{self.steps} steps, {self.replicas} runs, "
            f"{stopped} stopped early{end}"
        )
        self.stream.flush()
