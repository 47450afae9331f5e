"""The Box-Cox transform scaled by the geometric mean (Box & Cox 1964), so that residual sums of
squares compare across lambda. numpy only: fit, diagnose and report all use it."""
from __future__ import annotations

import numpy as np


def normalised(y: np.ndarray, lams: np.ndarray) -> np.ndarray:
    """Columns (y^l - 1) / (l * gm^(l-1)) for each lambda l, and gm * log y at l = 0; y > 0."""
    y = np.asarray(y, dtype=float)
    logy = np.log(y)
    gm = np.exp(logy.mean())
    cols = [gm * logy if lam == 0 else (y**lam - 1.0) / (lam * gm ** (lam - 1.0)) for lam in lams]
    return np.column_stack(cols)


def ln_residual_ss(y: np.ndarray, X: np.ndarray, lams: np.ndarray) -> np.ndarray:
    """ln(residual SS) of the least-squares fit of each normalised transform on X."""
    with np.errstate(all="ignore"):  # a response spanning hundreds of decades under- or overflows: NaN/inf
        Z = normalised(y, lams)
        Q, _ = np.linalg.qr(X)
        R = Z - Q @ (Q.T @ Z)
        return np.log(np.sum(R**2, axis=0))
