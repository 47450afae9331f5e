"""Confirmation runs: does what was measured at a point agree with what the fitted model predicts?

The last step of a response-surface study (Design-Expert's Confirmation; Montgomery, *Design and
Analysis of Experiments*, sec. 11.3): run the chosen settings again, n times, and compare the
mean of those runs with the model's prediction. The yardstick is the prediction interval for the
mean of n new runs,

    yhat ± t(1 - alpha/2, df_resid) · sqrt(se_mean² + sigma² / n),

which is wider than the confidence interval of the mean (the runs have their own noise) and
narrower than the single-run prediction interval as n grows. A mean outside it says the model
does not hold at that point (or the runs differ from those fitted: another rig, another season);
inside it, the model is confirmed there to within its own noise, which is all a confirmation can
say. ``t`` and ``p`` are the two-sided test of the observed mean against the prediction.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from ..errors import RsmInputError

ALPHA = 0.05


@dataclass(frozen=True)
class ConfirmationRow:
    """One response at one point: the observed mean of ``n`` runs against the prediction."""

    point: dict                 # factor -> value, actual units
    response: str
    n: int
    observed_mean: float
    observed_sd: float | None   # the runs' sample sd (None for a single run or a given mean)
    predicted: float
    pi_low: float               # prediction interval for the mean of n runs
    pi_high: float
    t: float
    p: float
    inside_ranges: bool         # the point lies inside every fitted factor range

    @property
    def confirmed(self) -> bool:
        return self.pi_low <= self.observed_mean <= self.pi_high

    @property
    def difference(self) -> float:
        return self.observed_mean - self.predicted


@dataclass(frozen=True)
class Confirmation:
    rows: tuple[ConfirmationRow, ...]
    alpha: float = ALPHA

    def to_frame(self):
        import pandas as pd

        return pd.DataFrame([{**r.point, "response": r.response, "n": r.n, "observed_mean": r.observed_mean,
                              "observed_sd": r.observed_sd, "predicted": r.predicted, "pi_low": r.pi_low,
                              "pi_high": r.pi_high, "difference": r.difference, "t": r.t, "p": r.p,
                              "confirmed": r.confirmed, "inside_ranges": r.inside_ranges} for r in self.rows])

    def to_dict(self) -> dict:
        from ..format import finite
        return {"alpha": self.alpha, "interval": f"{100 * (1 - self.alpha):g}% prediction interval for the mean of n runs",
                "rows": [{"point": r.point, "response": r.response, "n": r.n, "observed_mean": r.observed_mean,
                          "observed_sd": finite(r.observed_sd), "predicted": r.predicted, "pi_low": r.pi_low,
                          "pi_high": r.pi_high, "difference": r.difference, "t": finite(r.t), "p": finite(r.p),
                          "confirmed": r.confirmed, "inside_ranges": r.inside_ranges} for r in self.rows]}


def confirm_point(model, point: dict, values, alpha: float = ALPHA) -> ConfirmationRow:
    """The runs ``values`` (one or more measurements of ``model.response`` at ``point``) against the
    model's prediction there. ``values`` may also be ``(mean, n)``: a mean of n runs given as such."""
    if model.scale != "identity":
        raise RsmInputError(f"{model.response} is fitted on the {model.scale} scale (a share of picked apples): its "
                            "confirmation is a binomial count, not a mean of runs; compare the count with the "
                            "predicted rate instead")
    if model.df_resid < 1:
        raise RsmInputError(f"{model.response}: the fit has no residual degrees of freedom, so no prediction interval")
    if isinstance(values, tuple):
        mean, n = float(values[0]), int(values[1])
        sd = None
    else:
        arr = np.asarray(values, dtype=float)
        mean, n = float(arr.mean()), len(arr)
        sd = float(arr.std(ddof=1)) if n > 1 else None
    if n < 1:
        raise RsmInputError("--n must be at least 1")
    x = np.array([[float(point[f.name]) for f in model.factors]])
    X = model.design_matrix(x)
    predicted = float((X @ model.coef_coded)[0])
    var_mean = max(float(np.einsum("ij,jk,ik->i", X, model.cov_coded, X)[0]), 0.0)
    se = float(np.sqrt(var_mean + model.sigma ** 2 / n))
    tq = float(stats.t.ppf(1 - alpha / 2, model.df_resid))
    t = (mean - predicted) / se if se > 0 else float("nan")
    p = float(2 * stats.t.sf(abs(t), model.df_resid)) if se > 0 else float("nan")
    inside = all(min(f.low, f.high) - 1e-9 <= float(point[f.name]) <= max(f.low, f.high) + 1e-9 for f in model.factors)
    return ConfirmationRow(dict(point), model.response, n, mean, sd, predicted, predicted - tq * se,
                           predicted + tq * se, float(t), p, inside)


def confirm(models: dict, observations: list[tuple[dict, dict]], alpha: float = ALPHA) -> Confirmation:
    """``observations``: (point, {response: values or (mean, n)}) pairs; a response without a model
    is refused in one line."""
    rows = []
    for point, by_response in observations:
        for response, values in by_response.items():
            if response not in models:
                raise RsmInputError(f"{response} is not a response of the fit (responses: {', '.join(models)})")
            rows.append(confirm_point(models[response], point, values, alpha))
    return Confirmation(tuple(rows), alpha)
