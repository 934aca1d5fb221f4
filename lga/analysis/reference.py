"""The authors' published curves, as far as they can be read off their figures, and the shape
comparisons made against them (docs/validation.md).

The paper has no data files: the values here were read off its plots by eye and carry that
uncertainty (about 0.02-0.03 of the peak).
"""

from __future__ import annotations

import numpy as np

#: Fig. 13 (jam scene): flow rate against density, normalised by its peak (at rho ~ 0.21)
FIG13_FLOW = {0.05: 0.25, 0.10: 0.56, 0.16: 0.92, 0.21: 1.0, 0.28: 0.95, 0.35: 0.56, 0.5: 0.31,
              0.7: 0.11, 0.9: 0.02, 1.0: 0.0}  # fmt: skip


def fig13_shape(density, flow) -> dict:
    """Our mean flow curve against the paper's Fig. 13, both normalised by their peak.

    Parameters
    ----------
    density, flow : array-like
        Densities of a sweep and the mean flow rate at each (any order).

    Returns
    -------
    dict
        ``rmse``: root-mean-square difference of the normalised curves at the paper's read-off
        densities (ours taken at the nearest sweep density); ``tail``: mean flow at
        rho >= 0.9 over the peak (NaN without such densities); ``peak``: our largest mean flow;
        ``normalised``: our normalised flow at each read-off density.
    """
    d = np.asarray(density, dtype=float)
    f = np.asarray(flow, dtype=float)
    if d.size == 0 or d.shape != f.shape:
        raise ValueError("density and flow must be non-empty and of one shape")
    peak = float(f.max())
    if not peak > 0:
        raise ValueError("no flow: the curve cannot be normalised")
    ref = np.array(sorted(FIG13_FLOW))
    ours = np.array([f[np.argmin(np.abs(d - x))] / peak for x in ref])
    paper = np.array([FIG13_FLOW[x] for x in ref])
    high = d >= 0.9 - 1e-9
    return {
        "rmse": float(np.sqrt(np.mean((ours - paper) ** 2))),
        "tail": float(f[high].mean() / peak) if high.any() else float("nan"),
        "peak": peak,
        "normalised": dict(zip(ref.tolist(), ours.tolist(), strict=True)),
    }
