"""Response transforms: Box-Cox powers in {-1, -0.5, 0, 0.5} (1, no transform, is the base).
Scored by the Box-Cox profile likelihood, not by adding columns."""
from __future__ import annotations

import numpy as np

from ...fit.boxcox import normalised  # noqa: F401 (re-exported for attribute/select)
from ._base import Candidate, LibraryContext

KIND = "transform"
ORDER = 50  # its place in the library (kinds by ORDER, then name)
POWERS = {"inverse": -1.0, "inverse_sqrt": -0.5, "log": 0.0, "sqrt": 0.5}


def enumerate_candidates(ctx: LibraryContext) -> list[Candidate]:
    out = []
    for name, lam in POWERS.items():
        label = f"{name} (Box-Cox lambda {lam:g})"
        reason = None
        if ctx.model_mode:
            reason = "model mode: the external model predicts the untransformed response"
        elif not ctx.response_positive:
            reason = "the response has values <= 0"
        out.append(Candidate(KIND, label, f"transform:{name}", transform=name, lam=lam, skip_reason=reason))
    return out


def forward(y: np.ndarray, lam: float) -> np.ndarray:
    """The plain power transform (log for lambda 0)."""
    return np.log(y) if lam == 0 else y**lam


def inverse(z: np.ndarray, lam: float) -> np.ndarray:
    """Back to the response's units (the median, not the mean, under a symmetric error)."""
    with np.errstate(over="ignore", divide="ignore"):
        if lam == 0:
            return np.exp(np.clip(z, -700, 700))
        if lam > 0:
            return np.maximum(z, 0.0) ** (1.0 / lam)
        # negative powers: a predicted z at or below zero lies beyond the transform's range
        return np.where(z > 0, np.maximum(z, 1e-300) ** (1.0 / lam), np.inf)
