"""The errors lga raises for bad input; each message names the key and the allowed range.

A leaf module: every layer imports it, it imports nothing from lga.
"""


class ParameterError(ValueError):
    """A scene parameter or run option has a bad name or value."""


class SweepError(ValueError):
    """A sweep (file, override or expansion) is invalid; the message names the key."""


class AdaptError(ValueError):
    """An ``adapt`` block is invalid; the message names the key and what is allowed."""
