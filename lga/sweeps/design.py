"""The ``adapt:`` block of a sweep file: its keys, its checks and the :class:`Design` it states.

What a sweep file's parser needs of an error-targeted sweep, apart from how its rounds run
(:mod:`lga.sweeps.adapt`): the keys, the interval's definition, and a checked :class:`Design`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

from lga.errors import AdaptError
from lga.sweeps.points import format_value

#: keys of the ``adapt`` block (``workflow/schemas/sweep.schema.yaml`` has their types)
ADAPT_KEYS = (
    "axis",
    "range",
    "halfwidth",
    "backbone",
    "batch",
    "max_runs",
    "resolution",
    "confirm",
    "compare",
)
#: the parameter a scene must have for a jam outcome to mean something: an outlet
OUTLET_PARAM = "outlet_width"


#: The interval of an adaptive design: the profile-likelihood set {c : 2 (l_max - l_c) <= q}
#: with q = chi2_1(1 - (1 - confidence) * CALIBRATION) x (1 + SMALL_SAMPLE / runs). The
#: likelihood-ratio statistic of rho_c is wider than its chi-square law in samples of a few
#: hundred runs (the width w is learnt from the same runs, and the interval's length is
#: proportional to its estimate); the excess shrinks as 1 / runs. SMALL_SAMPLE was measured
#: in the coverage study (docs/adaptive.md): the plain interval covered 0.917 at +-0.01
#: (170 runs) and 0.94 at +-0.005 (500 runs), both a statistic about 1 + 45 / runs times
#: chi-square. (With fixed batches of 30 the level had to be raised to 0.97 instead.)
CALIBRATION = 1.0
SMALL_SAMPLE = 45.0
#: names the interval in the tables and in the workflow's job parameters
INTERVAL = (
    f"profile-likelihood, chi-square level = confidence, x (1 + {SMALL_SAMPLE:g} / runs)"
    if CALIBRATION == 1.0
    else f"profile-likelihood, chi-square level 1 - (1 - confidence) x {CALIBRATION}, "
    f"x (1 + {SMALL_SAMPLE:g} / runs)"
)


def interval_level(confidence: float, calibration: float = CALIBRATION) -> float:
    """Chi-square level of the adaptive design's interval for a nominal ``confidence``."""
    return 1.0 - (1.0 - confidence) * calibration


# ---------------------------------------------------------------------------- the block
@dataclass(frozen=True)
class Design:
    """A checked ``adapt`` block (see the module docstring for the meaning of each field)."""

    axis: str
    low: float
    high: float
    halfwidth: float
    step: float
    seeds: int
    batch: int
    max_runs: int
    resolution: float = 0.001
    confirm: int = 1
    compare: str = ""
    #: u of a placed run rho_c + w u is uniform in [-spread, spread]
    spread: float = 1.0
    #: rounds after the pilot run the runs predicted to reach the target (at least ``batch``,
    #: at most ``growth`` times the slice's runs so far); 0: every round has ``batch`` runs
    growth: float = 1.0
    #: the interval's chi-square level is 1 - (1 - confidence) * calibration
    calibration: float = 1.0
    #: the interval's threshold is the chi-square quantile times 1 + small_sample / runs
    small_sample: float = SMALL_SAMPLE

    @property
    def backbone(self) -> list[str]:
        """Canonical text of the backbone values: ``low``, ``low + step``, ... up to ``high``."""
        n = int(math.floor((self.high - self.low) / self.step + 1e-9)) + 1
        return unique_texts([self.low + i * self.step for i in range(n)], self.resolution)

    @property
    def ends(self) -> tuple[float, float]:
        return (self.low, self.high)

    @property
    def backbone_runs(self) -> int:
        return len(self.backbone) * self.seeds

    def settings(self) -> dict[str, Any]:
        """The stopping settings: a change of these continues from the rounds already run."""
        return {"halfwidth": self.halfwidth, "max_runs": self.max_runs}

    def placement(self) -> dict[str, Any]:
        """Everything but the stopping settings: a change of these starts the rounds anew."""
        out = asdict(self)
        for key in ("halfwidth", "max_runs", "compare"):
            out.pop(key)
        return out


def axis_text(value: float, resolution: float) -> str:
    """``value`` rounded to a multiple of ``resolution`` as short canonical text (``0.237``)."""
    decimals = max(0, -math.floor(math.log10(resolution) + 1e-9))
    q = round(round(value / resolution) * resolution, decimals + 2)
    return format_value(float(q))


def unique_texts(values, resolution: float) -> list[str]:
    texts = []
    for value in values:
        text = axis_text(value, resolution)
        if text not in texts:
            texts.append(text)
    return texts


def check_keys(block: Mapping[str, Any], where: str) -> None:
    """Unknown keys of an ``adapt`` block (and of its ``backbone``), named with the allowed
    ones; checked before the schema so that the message lists what is allowed."""
    for key in block:
        if key not in ADAPT_KEYS:
            raise AdaptError(
                f"{where}: key 'adapt/{key}': unknown key (allowed: {', '.join(ADAPT_KEYS)})"
            )
    backbone = block.get("backbone")
    for key in backbone if isinstance(backbone, dict) else ():
        if key not in ("step", "seeds"):
            raise AdaptError(
                f"{where}: key 'adapt/backbone/{key}': unknown key (allowed: step, seeds)"
            )


def check_block(sweep: Mapping[str, Any], params: Mapping[str, dict], where: str) -> Design:
    """Check the ``adapt`` block of a schema-checked sweep mapping; return its :class:`Design`.

    ``params`` is the scene's ``{parameter: schema fragment}`` (:func:`lga.model.scenes.scene_schemas`).
    Raises :class:`AdaptError` with one line ``WHERE: key 'adapt/KEY': ...`` naming the key and
    what is allowed.
    """
    block = sweep["adapt"]

    def fail(key, text):
        raise AdaptError(f"{where}: key 'adapt/{key}': {text}")

    check_keys(block, where)
    outputs = sweep.get("outputs", ["summary"])
    if "summary" not in outputs or not set(outputs) <= {"summary", "trace"}:
        raise AdaptError(
            f"{where}: key 'outputs': {outputs} with 'adapt' must hold 'summary' "
            "and at most 'trace' besides"
        )
    axis = block["axis"]
    fragment = params.get(axis)
    if fragment is None or fragment.get("type") != "number":
        floats = [name for name, frag in params.items() if frag.get("type") == "number"]
        fail(
            "axis",
            f"'{axis}' is not a real-valued parameter of scene "
            f"'{sweep['scene']}' (one of {', '.join(floats)})",
        )
    if OUTLET_PARAM not in params:
        fail(
            "axis",
            f"scene '{sweep['scene']}' has no outlet, so no jam outcome to fit "
            "(scenes with an outlet: hopper, jam)",
        )
    if axis in sweep.get("axes", {}):
        fail("axis", f"'{axis}' is also in 'axes'; the adapted axis is chosen by the rounds")
    if axis in sweep.get("set", {}):
        fail("axis", f"'{axis}' is also in 'set'; the adapted axis is chosen by the rounds")
    low, high = (float(v) for v in block["range"])
    lo_ok, hi_ok = fragment.get("minimum", -math.inf), fragment.get("maximum", math.inf)
    if not (lo_ok <= low < high <= hi_ok):
        fail(
            "range",
            f"[{low}, {high}] must be increasing and inside {axis}'s allowed [{lo_ok}, {hi_ok}]",
        )
    halfwidth = float(block["halfwidth"])
    if not 0 < halfwidth < (high - low) / 2:
        fail("halfwidth", f"{halfwidth} must be in (0, {(high - low) / 2:g}) (half the range)")
    resolution = float(block.get("resolution", 0.001))
    if not 0 < resolution <= halfwidth:
        fail("resolution", f"{resolution} must be in (0, halfwidth = {halfwidth}]")
    if 10 ** round(math.log10(resolution)) != resolution and not _decimal_step(resolution):
        fail("resolution", f"{resolution} must be a power of ten or 2 or 5 times one")
    backbone = block["backbone"]
    step = float(backbone["step"])
    if not resolution <= step <= high - low:
        fail("backbone/step", f"{step} must be in [resolution = {resolution}, {high - low:g}]")
    design = Design(
        axis=axis,
        low=low,
        high=high,
        halfwidth=halfwidth,
        step=step,
        seeds=int(backbone["seeds"]),
        batch=int(block["batch"]),
        max_runs=int(block["max_runs"]),
        resolution=resolution,
        confirm=int(block.get("confirm", 1)),
        compare=str(block.get("compare", "")),
    )
    if len(design.backbone) < 3:
        fail(
            "backbone/step",
            f"{step} gives {len(design.backbone)} values over the range; at least 3 are needed",
        )
    if design.max_runs < design.backbone_runs:
        fail(
            "max_runs",
            f"{design.max_runs} is below the backbone's "
            f"{len(design.backbone)} values x {design.seeds} seeds = "
            f"{design.backbone_runs} runs",
        )
    return design


def _decimal_step(value: float) -> bool:
    exponent = math.floor(math.log10(value) + 1e-9)
    mantissa = value / 10**exponent
    return any(abs(mantissa - m) < 1e-9 for m in (1, 2, 5))
