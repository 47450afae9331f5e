"""The lack-of-fit test: the residual sum of squares split into pure error (the spread of runs at
the same design point) and lack of fit, F = (SS_lof / df_lof) / (SS_pe / df_pe). Used by the
ANOVA (``rsm fit``) and by the diagnosis's detection tests (``rsm diagnose``)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats


@dataclass(frozen=True)
class LackOfFit:
    ss_lof: float
    df_lof: int
    ss_pe: float
    df_pe: int
    f: float          # inf when pure error is zero
    p: float


def lack_of_fit(points: np.ndarray, values: np.ndarray, ss_residual: float, n_params: int,
                decimals: int = 10) -> LackOfFit | None:
    """The test for a model of ``n_params`` parameters whose residual SS is ``ss_residual``.

    ``points`` (n, k): each run's design point, rounded to ``decimals`` to find the replicates
    (add a block column to keep replicates in different blocks apart); ``values``: the response
    or the model's residuals (the same pure error: the fit is constant at a point). None when
    there are no replicates or no degrees of freedom left for lack of fit."""
    _, groups = np.unique(np.round(np.asarray(points, dtype=float), decimals), axis=0, return_inverse=True)
    groups = groups.ravel()
    n_distinct = int(groups.max()) + 1
    values = np.asarray(values, dtype=float)
    means = np.bincount(groups, weights=values) / np.bincount(groups)
    ss_pe = float(np.sum((values - means[groups]) ** 2))
    df_pe, df_lof = len(values) - n_distinct, n_distinct - n_params
    if df_pe < 1 or df_lof < 1:
        return None
    ss_lof = ss_residual - ss_pe
    f = (ss_lof / df_lof) / (ss_pe / df_pe) if ss_pe > 0 else np.inf
    return LackOfFit(ss_lof, df_lof, ss_pe, df_pe, f, float(stats.f.sf(f, df_lof, df_pe)))
