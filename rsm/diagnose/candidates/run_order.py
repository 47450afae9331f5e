"""Run-order drift from ``--order-column``: linear and quadratic in the run order (per run)."""
from __future__ import annotations

import numpy as np

from ._base import Candidate, LibraryContext

KIND = "run_order"
ORDER = 40  # its place in the library (kinds by ORDER, then name)
OUTSIDE_FACTOR_SPACE = True  # a column of the data: tested in the detection gate
DRIFTS = ("linear", "quadratic")


def drift_centre(t: np.ndarray) -> float:
    """The quadratic drift's centre: the middle of the order's range (a fixed point, so runs added
    later get the same column)."""
    return 0.5 * float(np.min(t) + np.max(t))


def drift_column(t: np.ndarray, kind: str, centre: float) -> np.ndarray:
    """The drift's column at run positions ``t``: ``t`` (linear) or ``(t - centre)^2`` (quadratic)."""
    return t if kind == "linear" else (t - centre) ** 2


def enumerate_candidates(ctx: LibraryContext) -> list[Candidate]:
    if ctx.order is None:
        return []
    t = np.asarray(ctx.order, dtype=float)
    name = ctx.order_column
    centre = drift_centre(t)
    out = []
    for kind in DRIFTS:
        label, col = f"{name} ({kind} drift)", drift_column(t, kind, centre)[:, None]
        key = f"run_order:{label}"
        if np.ptp(t) == 0:
            out.append(Candidate(KIND, label, key, column=name, skip_reason="run order is constant"))
        else:
            out.append(Candidate(KIND, label, key, columns=col, column_names=(label,), column=name))
    return out
