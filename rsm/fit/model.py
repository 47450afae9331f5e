"""A fitted response-surface model that can predict: what ``rsm fit --json`` stores and what
``rsm optimise`` and ``rsm diagnose`` read back.

Coefficients and their covariance are in coded units; the factors carry the coding.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import RsmInputError
from ..factors import Factor, factors_from_dicts
from ..terms import Term, model_matrix, term_from_dict, term_to_dict


@dataclass(frozen=True)
class Prediction:
    """Predicted mean with 95% (or 1 - alpha) confidence and prediction intervals."""

    mean: np.ndarray
    se_mean: np.ndarray
    ci_low: np.ndarray
    ci_high: np.ndarray
    pi_low: np.ndarray
    pi_high: np.ndarray


@dataclass(frozen=True, eq=False)
class FittedModel:
    response: str
    factors: tuple[Factor, ...]
    terms: tuple[Term, ...]          # model terms without the intercept
    coef_coded: np.ndarray           # intercept first, then one per term
    cov_coded: np.ndarray            # covariance of coef_coded
    sigma: float                     # residual standard deviation
    df_resid: int
    scale: str = "identity"          # "logit": fitted on the logit scale, predicts the rate (rsm.fit.logit)
    # the smallest and largest response of the fitted runs, in the response's units (the rate, for a
    # logit fit): rsm optimise's default goal limits, as Design-Expert's; None in older fit files
    observed_range: tuple[float, float] | None = None

    @property
    def factor_names(self) -> list[str]:
        return [f.name for f in self.factors]

    def code(self, x_actual) -> np.ndarray:
        x = np.atleast_2d(np.asarray(x_actual, dtype=float))
        if x.shape[1] != len(self.factors):
            raise ValueError(f"expected {len(self.factors)} factor columns, got {x.shape[1]}")
        return np.column_stack([f.code(x[:, j]) for j, f in enumerate(self.factors)])

    def design_matrix(self, x_actual) -> np.ndarray:
        return model_matrix(self.code(x_actual), list(self.terms))

    def _out(self, z):
        if self.scale == "logit":
            from .logit import inverse_logit
            return inverse_logit(z)
        return z

    def predict(self, x_actual) -> np.ndarray:
        """Predicted response at points given in actual units, shape (n_points,)."""
        return self._out(self.design_matrix(x_actual) @ self.coef_coded)

    def predict_intervals(self, x_actual, alpha: float = 0.05) -> Prediction:
        X = self.design_matrix(x_actual)
        mean = X @ self.coef_coded
        var_mean = np.maximum(np.einsum("ij,jk,ik->i", X, self.cov_coded, X), 0.0)  # >= 0 up to round-off
        se_mean = np.sqrt(var_mean)
        se_pred = np.sqrt(var_mean + self.sigma**2)
        from scipy import stats  # imported here: scipy.stats takes ~1 s to import

        t = stats.t.ppf(1 - alpha / 2, self.df_resid) if self.df_resid > 0 else np.nan
        if self.scale != "identity":   # intervals on the fitted scale, mapped back (monotone); se by the delta method
            p = self._out(mean)
            return Prediction(p, se_mean * p * (1 - p), self._out(mean - t * se_mean), self._out(mean + t * se_mean),
                              self._out(mean - t * se_pred), self._out(mean + t * se_pred))
        return Prediction(mean, se_mean, mean - t * se_mean, mean + t * se_mean,
                          mean - t * se_pred, mean + t * se_pred)

    def to_dict(self) -> dict:
        names = self.factor_names
        return {
            "terms": [term_to_dict(t, names) for t in self.terms],
            "coef_coded": [float(c) for c in self.coef_coded],
            "cov_coded": [[float(v) for v in row] for row in self.cov_coded],
            "sigma": float(self.sigma),
            "df_resid": int(self.df_resid),
            "scale": self.scale,
            **({"observed_range": [float(v) for v in self.observed_range]} if self.observed_range else {}),
        }

    @classmethod
    def from_dict(cls, response: str, factors: list[Factor], d: dict) -> "FittedModel":
        names = [f.name for f in factors]
        terms = tuple(term_from_dict(t, names) for t in d["terms"])
        coef = np.asarray(d["coef_coded"], dtype=float)
        cov = np.asarray(d["cov_coded"], dtype=float)
        if coef.shape != (len(terms) + 1,) or cov.shape != (len(terms) + 1,) * 2:
            raise ValueError("coefficient and covariance sizes do not match the terms")
        scale = d.get("scale", "identity")   # fits written before scales existed are identity
        if scale not in ("identity", "logit"):
            raise ValueError(f"unknown model scale {scale!r}")
        observed = d.get("observed_range")   # fits written before it existed have none
        return cls(response, tuple(factors), terms, coef, cov, float(d["sigma"]), int(d["df_resid"]), scale,
                   None if observed is None else (float(observed[0]), float(observed[1])))


def load_models(path: str | Path) -> dict[str, FittedModel]:
    """Read every response's model from a fit JSON written by ``rsm fit --json``, checked
    against its schema (``rsm.fit.schema``) first: a wrong type or a non-finite number is one line."""
    from ..io import read_json
    from .schema import check_fit_document

    path = Path(path)
    data = read_json(path, "fit file")
    check_fit_document(data, f"fit file {path}")
    try:
        factors = factors_from_dicts(data["factors"])
        return {name: FittedModel.from_dict(name, factors, r["model"]) for name, r in data["responses"].items()}
    except (KeyError, TypeError, ValueError) as exc:
        raise RsmInputError(f"fit file {path} is not a fit written by 'rsm fit --json' ({exc})") from None
