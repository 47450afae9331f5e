"""Bounded nonlinear least squares of a set of effects' parameters, and its leave-one-group-out error.

The objective is the sum of squared weighted residuals z = (predicted - measured) / sigma
(``rsm.calibrate.noise``). ``scipy.optimize.least_squares`` (method "trf", ``x_scale`` = each
parameter's range) minimises it within the parameters' bounds; its Jacobian is a forward
difference computed as ONE batch of predictions (all perturbed states at once), so a
solver-backed predictor can solve them in parallel and reuse them from its store. A row the
model gives no value for (e.g. no separation) counts as a residual of ``MISSING_Z``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ..errors import RsmInputError
from .effects import Effect
from .predict import Evaluator

MISSING_Z = 10.0


@dataclass(frozen=True)
class FitResult:
    values: np.ndarray        # fitted parameter values, in the order of Problem.parameters
    cost: float               # sum of squared weighted residuals over the fitted rows
    predicted: np.ndarray     # every row's prediction at ``values`` (NaN: none)
    z: np.ndarray             # every row's weighted residual at ``values``
    jac: np.ndarray | None    # d z / d values over the fitted rows, at ``values``
    success: bool
    message: str


class Problem:
    """The model with ``effects`` switched on: their parameters are the unknowns."""

    def __init__(self, evaluator: Evaluator, y: np.ndarray, sigma: np.ndarray, effects: tuple[Effect, ...],
                 fd_step: float = 1e-3, fixed: dict | None = None):
        self.evaluator, self.y, self.sigma, self.effects = evaluator, y, sigma, tuple(effects)
        names = [p.name for e in self.effects for p in e.parameters]
        if len(set(names)) != len(names):
            raise RsmInputError(f"effects {', '.join(e.name for e in self.effects)} set the same model parameter")
        # discrete effects are not fitted by least squares: they are set (``fixed``) by the loop
        self.fixed = dict(fixed or {})
        missing = [p.name for e in self.effects if e.discrete for p in e.parameters if p.name not in self.fixed]
        if missing:
            raise RsmInputError(f"discrete parameter {missing[0]} has no value")
        self.parameters = tuple(p for e in self.effects if not e.discrete for p in e.parameters)
        self.low = np.array([p.low for p in self.parameters], float)
        self.high = np.array([p.high for p in self.parameters], float)
        self.scale = self.high - self.low
        self.fd_step = fd_step

    @property
    def size(self) -> int:
        return len(self.parameters)

    def overrides(self, values) -> dict:
        return {**self.fixed, **{p.name: float(v) for p, v in zip(self.parameters, values)}}

    def predict(self, states) -> np.ndarray:
        return self.evaluator.predict([self.overrides(v) for v in states])

    def why(self, values, j: int) -> str:
        """Why row ``j`` has no value at ``values`` ('' if it has one; see ``Evaluator.why``)."""
        return self.evaluator.why(self.overrides(values), j)

    def weighted(self, predicted: np.ndarray) -> np.ndarray:
        z = (predicted - self.y) / self.sigma
        return np.where(np.isnan(z), MISSING_Z, z)

    def _steps(self, x):
        h = self.fd_step * self.scale
        return np.where(x + h > self.high, -h, h)

    def fit(self, x0, mask=None, max_nfev: int = 200) -> FitResult:
        """Least squares from ``x0`` over the rows in ``mask`` (all rows when None)."""
        mask = np.ones(len(self.y), bool) if mask is None else np.asarray(mask, bool)
        if self.size == 0:
            pred = self.predict([np.zeros(0)])[0]
            z = self.weighted(pred)
            return FitResult(np.zeros(0), float(np.sum(z[mask] ** 2)), pred, z, None, True, "no parameters")
        x0 = np.clip(np.asarray(x0, float), self.low, self.high)

        def fun(x):
            return self.weighted(self.predict([x])[0])[mask]

        def jac(x):
            h = self._steps(x)
            states = [x] + [x + np.eye(self.size)[j] * h[j] for j in range(self.size)]
            z = self.weighted(self.predict(states))[:, mask]
            return ((z[1:] - z[0]) / h[:, None]).T

        res = least_squares(fun, x0, jac=jac, bounds=(self.low, self.high), method="trf", x_scale=self.scale,
                            max_nfev=max_nfev)
        pred = self.predict([res.x])[0]
        z = self.weighted(pred)
        return FitResult(res.x, float(np.sum(z[mask] ** 2)), pred, z, jac(res.x), bool(res.success),
                         str(res.message))

    def scan_start(self, current: np.ndarray, new: slice, points: int, keep=None) -> np.ndarray:
        """A start for the fit: the best of a grid over the new effect's parameters (``new``),
        the others at ``current``, evaluated as one batch. Guards against a local minimum of a
        nonlinear effect. ``keep`` (rows): when some grid points give a value for every one of
        these rows, the best of those (a row without a value costs only MISSING_Z)."""
        grids = [np.linspace(lo, hi, points) for lo, hi in zip(self.low[new], self.high[new])]
        mesh = np.array(np.meshgrid(*grids, indexing="ij")).reshape(len(grids), -1).T
        states = []
        for point in mesh:
            x = current.copy()
            x[new] = point
            states.append(x)
        predicted = self.predict(states)
        costs = np.sum(self.weighted(predicted) ** 2, axis=1)
        if keep is not None:
            lost = np.isnan(predicted[:, np.asarray(keep, bool)]).any(axis=1)
            if not lost.all():
                costs = np.where(lost, np.inf, costs)
        return states[int(np.argmin(costs))]

    def heldout(self, x_full: np.ndarray, groups: list[np.ndarray]) -> np.ndarray:
        """Each row's prediction by the model refitted without the row's group (leave one group
        out), started from the fit on all rows. Without parameters, the in-sample prediction."""
        return self.heldout_fits(x_full, groups)[0]

    def heldout_fits(self, x_full: np.ndarray, groups: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """``heldout``'s predictions and, per row, the parameter values that predicted it (the
        refit without its group; ``len(rows) x size``), so that a missing value can be explained."""
        n = len(self.y)
        if self.size == 0:
            return self.predict([np.zeros(0)])[0], np.zeros((n, 0))
        values = np.tile(np.asarray(x_full, float), (n, 1))
        out = np.full(n, np.nan)
        for idx in groups:
            mask = np.ones(n, bool)
            mask[idx] = False
            if not mask.any():
                out[idx] = self.predict([x_full])[0][idx]
                continue
            fit = self.fit(x_full, mask)
            out[idx] = fit.predicted[idx]
            values[idx] = fit.values
        return out, values

    def interval(self, fit: FitResult, n_rows: int, level_z: float = 1.959963984540054):
        """Wald intervals (``level_z`` standard errors; 95% by default) from (J^T J)^-1, scaled by
        the reduced chi-square when it exceeds 1, clipped to the bounds; and the correlations."""
        if fit.jac is None or self.size == 0:
            return [], np.zeros((0, 0))
        jtj = fit.jac.T @ fit.jac
        cov = np.linalg.pinv(jtj)
        dof = max(n_rows - self.size, 1)
        cov = cov * max(1.0, fit.cost / dof)
        se = np.sqrt(np.clip(np.diag(cov), 0, None))
        singular = np.linalg.matrix_rank(jtj) < self.size
        intervals = []
        for j in range(self.size):
            if singular or not math.isfinite(se[j]):
                intervals.append([float(self.low[j]), float(self.high[j])])
            else:
                intervals.append([float(max(self.low[j], fit.values[j] - level_z * se[j])),
                                  float(min(self.high[j], fit.values[j] + level_z * se[j]))])
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = cov / np.outer(se, se)
        return intervals, np.nan_to_num(corr)


def heldout_choice(problems: list[Problem], x_full: np.ndarray, groups: list[np.ndarray]) -> np.ndarray:
    """Leave one group out for a discrete choice: for each group, the choice (one Problem each,
    same continuous parameters) that fits the other groups best, refitted, predicts the group."""
    n = len(problems[0].y)
    out = np.full(n, np.nan)
    for idx in groups:
        mask = np.ones(n, bool)
        mask[idx] = False
        fits = [pr.fit(x_full, mask) for pr in problems]
        best = min(fits, key=lambda f: f.cost)
        out[idx] = best.predicted[idx]
    return out
