"""The statistics of the adaptive sweeps (:mod:`lga.sweeps.adapt`): the profile-likelihood
interval of ``rho_c``, the placement of a slice's next runs, the stopping rule, and the same
design run on a synthetic logistic truth (:func:`simulate_slice`).

SciPy is imported where a function needs it: the worker processes of the driver import this
module (through :mod:`lga.sweeps.adapt.plan`) only to run points, and SciPy's stats and
optimize take about a second to load.
"""

from __future__ import annotations

import hashlib
import math

import numpy as np

from lga.sweeps.design import Design, axis_text, interval_level

#: candidate runs drawn for a predicted round (it takes the first ones it needs, at most the
#: runs left); a fixed number, so the candidates do not depend on max_runs
POOL = 3000


def grouped(x, y):
    """Distinct values of ``x`` with their run counts ``n`` and jam counts ``k``."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=bool)
    xs, inv = np.unique(x, return_inverse=True)
    n = np.bincount(inv, minlength=xs.size).astype(float)
    k = np.bincount(inv, weights=y, minlength=xs.size)
    return xs, n, k


def loglik(c, s, x, n, k):
    """Log-likelihood of ``(rho_c, 1/w) = (c, s)`` for grouped counts (broadcasts c, s)."""
    from scipy import special

    t = np.asarray(s, dtype=float)[..., None] * (x - np.asarray(c, dtype=float)[..., None])
    return np.sum(k * special.log_expit(t) + (n - k) * special.log_expit(-t), axis=-1)


def _profile_s(c, x, n, k, s_max, iters=40, s0=None):
    """``max over 0 <= s <= s_max`` of :func:`loglik` for each ``c`` (an array).

    The log-likelihood is concave in ``s``, so its score is decreasing: a safeguarded Newton
    iteration (a bisection, in ``log s``, whenever the step leaves the bracket) finds the
    maximiser. Returns (profile log-likelihood, maximising s), one of each per ``c``.
    """
    from scipy import special

    c = np.atleast_1d(np.asarray(c, dtype=float))
    z = x[None, :] - c[:, None]

    def derivatives(s):
        p = special.expit(s[:, None] * z)
        return np.sum(z * (k - n * p), axis=1), -np.sum(n * z * z * p * (1.0 - p), axis=1)

    s_min = s_max * 1e-12
    lo = np.full(c.size, s_min)
    hi = np.full(c.size, float(s_max))
    top = derivatives(hi)[0] >= 0
    bottom = derivatives(lo)[0] <= 0
    s = np.sqrt(lo * hi) if s0 is None else np.clip(np.broadcast_to(s0, c.shape), s_min, s_max)
    for _ in range(iters):
        g, h = derivatives(s)
        lo = np.where(g > 0, s, lo)
        hi = np.where(g > 0, hi, s)
        step = s - g / np.where(h < 0, h, -np.inf)
        inside = (step > lo) & (step < hi)
        new = np.where(inside, step, np.sqrt(lo * hi))
        if np.all(np.abs(new - s) <= 1e-10 * s):
            s = new
            break
        s = new
    s = np.where(top, s_max, np.where(bottom, 0.0, s))
    return loglik(c, s, x, n, k) if c.size else np.array([]), s


def profile_ci(x, y, low, high, *, confidence=0.95, w_min=0.001, scale=1.0) -> dict:
    """Maximum-likelihood ``rho_c`` of the logistic and its profile-likelihood interval.

    ``x``: the runs' axis values, ``y``: jammed (bool); ``rho_c`` is searched in
    ``[low, high]`` and the width ``w = 1/s`` in ``[w_min, inf)`` (``s`` in ``[0, 1/w_min]``:
    separated data give a finite answer, the transition resolved to ``w_min``). The interval is
    ``{c : 2 (max l - max_s l(c, s)) <= chi2_1(confidence)}`` searched outward from the
    maximum; where it reaches an end of ``[low, high]`` that end is the bound (``status`` says
    ``"range"``).

    Returns a dict: ``rho_c``, ``low``, ``high``, ``halfwidth``, ``width`` (w at the maximum),
    ``status`` (``"ok"``, ``"range"``: a bound at the end of the search range, or
    ``"no-trend"``: the profile is flat), ``n_runs``, ``n_values``.
    """
    from scipy import stats  # imported here: a worker that only plans loads no SciPy

    from lga.analysis.profile import profile_interval  # (it loads scipy.optimize)

    xs, n, k = grouped(x, y)
    s_max = 1.0 / w_min
    q = stats.chi2.ppf(confidence, 1) * scale
    grid = np.unique(np.concatenate([[low, high], xs, 0.5 * (xs[1:] + xs[:-1])]))
    grid = grid[(grid >= low) & (grid <= high)]
    prof, s_grid = _profile_s(grid, xs, n, k, s_max)
    s_start = max(float(s_grid[int(np.argmax(prof))]), s_max * 1e-9)

    def neg(c):  # -ln L maximised over the slope, so the threshold is q / 2
        return -_profile_s(np.array([c]), xs, n, k, s_max, s0=s_start)[0][0]

    fit = profile_interval(neg, grid, q / 2, values=-prof, xatol=1e-6, xtol=1e-7, edges="nearest")
    c_hat = fit.estimate
    s_hat = _profile_s(np.array([c_hat]), xs, n, k, s_max)[1][0]  # the slope 1/w at the maximum
    status = "range" if fit.low_open or fit.high_open else "ok"
    if not np.any(fit.values - fit.minimum > q / 2):
        status = "no-trend"
    ends = (fit.low, fit.high)
    lo_ci, hi_ci = min(ends[0], c_hat), max(ends[1], c_hat)
    return {
        "rho_c": float(c_hat),
        "low": float(lo_ci),
        "high": float(hi_ci),
        "halfwidth": float(0.5 * (hi_ci - lo_ci)),
        "width": float(1.0 / s_hat) if s_hat > 0 else math.inf,
        "status": status,
        "n_runs": int(n.sum()),
        "n_values": int(xs.size),
    }


def posterior_draws(x, y, design: Design, rng, size: int, fit: dict | None = None):
    """``size`` draws of ``(rho_c, w)`` from the grid posterior (flat in ``rho_c`` over the
    range, flat in ``log w`` over [resolution, range / 2]); the ``rho_c`` grid spans the
    95 % profile interval ``fit`` (computed if not given) and three times its length on either
    side (about +-12 standard errors), outside of which the posterior mass is negligible."""
    fit = fit or profile_ci(x, y, design.low, design.high, w_min=design.resolution)
    margin = 3.0 * max(fit["high"] - fit["low"], 4 * design.resolution)
    c_lo = max(design.low, fit["low"] - margin)
    c_hi = min(design.high, fit["high"] + margin)
    cs = np.linspace(c_lo, c_hi, 121)
    ws = np.geomspace(design.resolution, (design.high - design.low) / 2, 32)
    xs, n, k = grouped(x, y)
    ll = loglik(cs[:, None], 1.0 / ws[None, :], xs, n, k)
    p = np.exp(ll - ll.max()).ravel()
    cell = rng.choice(p.size, size=size, p=p / p.sum())
    ic, iw = np.unravel_index(cell, (cs.size, ws.size))
    dc = (cs[1] - cs[0]) * (rng.random(size) - 0.5)
    dlw = math.log(ws[1] / ws[0]) * (rng.random(size) - 0.5)
    return cs[ic] + dc, ws[iw] * np.exp(dlw)


def draws(x, y, design: Design, rng, size: int, fit: dict | None = None) -> np.ndarray:
    """``size`` new axis values in the order drawn: ``rho_c + w * u``, ``(rho_c, w)`` from
    :func:`posterior_draws`, ``u`` uniform in [-spread, spread], rounded to the resolution and
    clipped to the range."""
    c, w = posterior_draws(x, y, design, rng, size, fit)
    u = rng.uniform(-design.spread, design.spread, size)
    v = np.clip(c + w * u, design.low, design.high)
    return np.round(v / design.resolution) * design.resolution


def place(x, y, design: Design, rng, size: int, fit: dict | None = None) -> list[str]:
    """Axis values (canonical text) of ``size`` new runs (:func:`draws`), sorted (the order of
    the runs does not matter)."""
    v = draws(x, y, design, rng, size, fit)
    return sorted((axis_text(value, design.resolution) for value in v), key=float)


def information(x, c: float, w: float) -> np.ndarray:
    """Fisher information matrix of ``(rho_c, 1/w)`` of runs at ``x`` under the logistic
    ``(c, w)``: the sum over runs of p (1 - p) [[s^2, -s z], [-s z, z^2]], s = 1/w, z = x - c."""
    from scipy import special

    s = 1.0 / w
    z = np.asarray(x, dtype=float) - c
    p = special.expit(s * z)
    q = p * (1.0 - p)
    return np.array(
        [[s * s * q.sum(), -s * (q * z).sum()], [-s * (q * z).sum(), (q * z * z).sum()]]
    )


def runs_to_target(x, new, fit: dict, halfwidth: float, level: float) -> int:
    """Fewest of the candidate runs ``new`` (in order) that, added to the runs ``x``, bring the
    half-width of rho_c to ``halfwidth``, predicted from the Fisher information on rho_c (w
    profiled out, at the fit's (rho_c, w)): the half-width scales as information^(-1/2) from
    the fit's own half-width. ``len(new)`` when even all of them do not."""
    from scipy import special, stats

    w = fit["width"]
    if not (np.isfinite(w) and w > 0):
        return len(new)
    z = np.asarray(new, dtype=float) - fit["rho_c"]
    s = 1.0 / w
    p = special.expit(s * z)
    q = p * (1.0 - p)
    base = information(x, fit["rho_c"], w)
    now = base[0, 0] - base[0, 1] ** 2 / base[1, 1] if base[1, 1] > 0 else base[0, 0]
    if fit["halfwidth"] <= 2.0 * halfwidth:
        need = now * (fit["halfwidth"] / halfwidth) ** 2
    else:
        need = stats.chi2.ppf(level, 1) / halfwidth**2
    a = base[0, 0] + s * s * np.cumsum(q)
    b = base[0, 1] - s * np.cumsum(q * z)
    d = base[1, 1] + np.cumsum(q * z * z)
    profiled = a - b * b / np.where(d > 0, d, np.inf)
    reached = np.nonzero(profiled >= need)[0]
    return int(reached[0]) + 1 if reached.size else len(new)


def decide(history: list[dict], n_runs: int, design: Design) -> str:
    """State of a slice after its fits ``history``: ``"met"`` (the target in the last
    ``confirm`` fits, each with status ``ok``: an interval that ends at an end of the range
    (``range``) or a flat profile (``no-trend``) has not located rho_c, however narrow),
    ``"max_runs"`` (out of runs), else ``"open"``."""
    last = history[-design.confirm :]
    if len(last) == design.confirm and all(
        h["halfwidth"] <= design.halfwidth and h.get("status", "ok") == "ok" for h in last
    ):
        return "met"
    if n_runs >= design.max_runs:
        return "max_runs"
    return "open"


def stream(master_seed: int, key: str, slice_round: int) -> np.random.Generator:
    """The placement generator of one slice's round: from the master seed, a text key of the
    slice (its parameters) and the round number, through ``SeedSequence``."""
    digest = hashlib.sha256(f"adapt:{key}".encode()).digest()
    words = [int.from_bytes(digest[i : i + 4], "little") for i in range(0, 16, 4)]
    seq = np.random.SeedSequence(entropy=int(master_seed), spawn_key=(*words, slice_round))
    return np.random.default_rng(seq)


def next_values(x, y, history, design: Design, rng, confidence: float = 0.95) -> list[str]:
    """Axis values of a slice's next round: the backbone first, then the pilot (``batch``
    runs), then rounds of the runs :func:`runs_to_target` predicts (at least ``batch``, at
    most ``growth`` times the runs so far), all placed by :func:`draws`."""
    if not history:
        return [v for v in design.backbone for _ in range(design.seeds)]
    room = design.max_runs - len(x)
    if not design.growth or len(history) < 2:  # the pilot round (or fixed batches)
        return place(x, y, design, rng, min(design.batch, room), history[-1])
    # always POOL candidates, so the runs placed do not depend on how many are left
    # (a larger max_runs continues with the same runs) unless the cap itself binds
    pool = draws(x, y, design, rng, POOL, history[-1])
    level = interval_level(confidence, design.calibration)
    need = runs_to_target(x, pool, history[-1], design.halfwidth, level)
    size = min(need, max(design.batch, math.ceil(design.growth * len(x))))
    size = min(room, max(design.batch, size))
    return sorted((axis_text(v, design.resolution) for v in pool[:size]), key=float)


def fit_entry(x, y, design: Design, slice_round: int, confidence: float) -> dict:
    """A slice's fit after a round: :func:`profile_ci` at :func:`interval_level`."""
    level = interval_level(confidence, design.calibration)
    scale = 1.0 + design.small_sample / max(len(x), 1)
    fit = profile_ci(
        x, y, design.low, design.high, confidence=level, w_min=design.resolution, scale=scale
    )
    return {"round": slice_round, "runs": int(len(x)), **fit}


# ---------------------------------------------------------------------------- synthetic
def simulate_slice(c_true, w_true, design: Design, seed: int, *, confidence=0.95):
    """Run the adaptive design on a synthetic logistic truth (Bernoulli outcomes).

    Same placement, fitting and stopping as the workflow; outcomes are drawn from
    ``P(jam | x) = 1 / (1 + exp(-(x - c_true) / w_true))`` with a generator of ``seed``.
    Returns ``(history, x, y)``: the fits after each round and all runs.
    """
    outcome_rng = np.random.default_rng([int(seed), 1])
    x = np.empty(0)
    y = np.empty(0, dtype=bool)
    history: list[dict] = []
    while True:
        if history and decide(history, len(x), design) != "open":
            return history, x, y
        rng = stream(seed, "synthetic", len(history))
        new = next_values(x, y, history, design, rng, confidence)
        new = np.array([float(v) for v in new])
        p = 1.0 / (1.0 + np.exp(-(new - c_true) / w_true))
        x = np.concatenate([x, new])
        y = np.concatenate([y, outcome_rng.random(new.size) < p])
        history.append(fit_entry(x, y, design, len(history), confidence))
