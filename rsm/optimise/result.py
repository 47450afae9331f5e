"""Result objects: a described point (factors, predicted responses with intervals, desirabilities,
flags) and the result of an optimisation. All values in actual units."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..format import float_or_nan
from .evaluate import Evaluator
from .problem import OptimisationProblem


@dataclass(frozen=True)
class ResponsePrediction:
    """Predicted mean of one response with 95% confidence and prediction intervals."""

    mean: float
    ci_low: float
    ci_high: float
    pi_low: float
    pi_high: float

    def to_dict(self) -> dict:
        return {"mean": self.mean, "ci_low": self.ci_low, "ci_high": self.ci_high,
                "pi_low": self.pi_low, "pi_high": self.pi_high}

    @classmethod
    def from_dict(cls, d: dict) -> "ResponsePrediction":
        return cls(*(float_or_nan(d.get(k)) for k in ("mean", "ci_low", "ci_high", "pi_low", "pi_high")))


@dataclass(frozen=True)
class Solution:
    """One point, described the same way whether the search found it or the user gave it."""

    factors: dict[str, float]
    responses: dict[str, ResponsePrediction]
    desirability: dict[str, float]       # individual d per goal name
    overall: float                        # D
    on_bound: tuple[str, ...]             # e.g. ("twist_rad_s=high",)
    on_constraint: tuple[str, ...]
    outside_bounds: tuple[str, ...]       # factors outside the search bounds (only --at points)
    outside_fitted_range: tuple[str, ...]  # factors outside the fitted (design) ranges
    outside_design_hull: bool | None      # None when no design points were given
    source: str = ""

    @property
    def outside_design(self) -> bool:
        return bool(self.outside_fitted_range) or bool(self.outside_design_hull)

    def to_dict(self) -> dict:
        return {
            "factors": dict(self.factors),
            "responses": {k: v.to_dict() for k, v in self.responses.items()},
            "desirability": {"individual": dict(self.desirability), "overall": self.overall},
            "flags": {"on_bound": list(self.on_bound), "on_constraint": list(self.on_constraint),
                      "outside_bounds": list(self.outside_bounds),
                      "outside_fitted_range": list(self.outside_fitted_range),
                      "outside_design_hull": self.outside_design_hull,
                      "outside_design": self.outside_design},
            "source": self.source,
        }

    @classmethod
    def from_dict(cls, d: dict) -> "Solution":
        flags = d.get("flags") or {}
        des = d.get("desirability") or {}
        return cls({k: float_or_nan(v) for k, v in d["factors"].items()},
                   {k: ResponsePrediction.from_dict(v) for k, v in (d.get("responses") or {}).items()},
                   {k: float_or_nan(v) for k, v in (des.get("individual") or {}).items()}, float_or_nan(des.get("overall")),
                   tuple(flags.get("on_bound") or ()), tuple(flags.get("on_constraint") or ()),
                   tuple(flags.get("outside_bounds") or ()), tuple(flags.get("outside_fitted_range") or ()),
                   flags.get("outside_design_hull"), str(d.get("source", "")))

    def to_row(self) -> dict:
        """One flat row: factors, each response's mean and 95% PI, each d, D and the flags."""
        row = dict(self.factors)
        for r, p in self.responses.items():
            row.update({r: p.mean, f"{r}_pi_low": p.pi_low, f"{r}_pi_high": p.pi_high})
        row.update({f"d({g})": v for g, v in self.desirability.items()})
        row.update(D=self.overall, on_bound=", ".join(self.on_bound), outside_design=self.outside_design)
        return row


@dataclass(frozen=True)
class OptimisationResult:
    problem: OptimisationProblem
    solutions: tuple[Solution, ...]       # best first
    sample_points: int
    sample_fraction_at_best: float
    seed: int

    @property
    def best(self) -> Solution:
        return self.solutions[0]

    @property
    def plateau(self) -> bool:
        """True when more than one sample point already reaches the best D: D is flat there
        and the listed best point is one of many equally desirable ones."""
        return self.best.overall > 0 and self.sample_fraction_at_best * self.sample_points > 1.0

    @property
    def no_desirable_point(self) -> bool:
        return self.best.overall <= 0.0

    def to_dict(self) -> dict:
        best = self.best
        return {
            **self.problem.to_dict(),
            "solutions": [s.to_dict() for s in self.solutions],
            "flags": {
                "on_bound": bool(best.on_bound), "on_bound_factors": list(best.on_bound),
                "outside_design": best.outside_design,
                "plateau": self.plateau, "sample_fraction_at_best": self.sample_fraction_at_best,
                "no_desirable_point": self.no_desirable_point,
            },
            "search": {"seed": self.seed, "sample_points": self.sample_points},
            "warnings": list(self.problem.warnings),
        }

    def to_frame(self):
        """The solutions, best first, one row each (Solution.to_row)."""
        import pandas as pd

        return pd.DataFrame([s.to_row() for s in self.solutions])


class HullTest:
    """Whether points lie inside the convex hull of the design points (coded units)."""

    def __init__(self, ev: Evaluator, design_points):
        self.tri = None
        if design_points is not None:
            from scipy.spatial import Delaunay, QhullError
            try:
                self.tri = Delaunay(ev.encode(design_points))
            except (QhullError, ValueError):
                self.tri = None  # degenerate design (points on a hyperplane): no hull to test

    def inside(self, z) -> bool | None:
        if self.tri is None:
            return None
        return bool(self.tri.find_simplex(np.atleast_2d(z), tol=1e-9)[0] >= 0)


BOUND_TOL_CODED = 1e-5  # a coordinate this close (coded units) to a bound is "on" it
CONSTRAINT_TOL_CODED = 1e-6


def describe(problem: OptimisationProblem, ev: Evaluator, z_coded, source: str = "", hull: HullTest | None = None,
             alpha: float = 0.05) -> Solution:
    z = np.asarray(z_coded, dtype=float).reshape(1, -1)
    box = problem.bounds_coded()
    # a coordinate within rounding of a bound is the bound (no 6.7e-16 rad/s in reports)
    z = np.where(np.abs(z - box[:, 0]) < 1e-12, box[:, 0], np.where(np.abs(z - box[:, 1]) < 1e-12, box[:, 1], z))
    x = ev.decode(z)
    x = np.where(z == box[:, 0], [b.low for b in problem.bounds], np.where(z == box[:, 1],
                                                                             [b.high for b in problem.bounds], x))
    D, d = ev.desirability(z)
    names = problem.factor_names
    held = problem.fixed_factors
    on_bound, outside_bounds, outside_fit = [], [], []
    for j, name in enumerate(names):
        if name in held:   # held by an equal goal: its value exactly as given, and never "on a bound"
            if abs(x[0, j] - held[name]) <= 1e-12 * max(1.0, abs(held[name])):
                x[0, j] = held[name]
        elif abs(z[0, j] - box[j, 0]) <= BOUND_TOL_CODED:
            on_bound.append(f"{name}=low")
        elif abs(z[0, j] - box[j, 1]) <= BOUND_TOL_CODED:
            on_bound.append(f"{name}=high")
        if z[0, j] < box[j, 0] - BOUND_TOL_CODED or z[0, j] > box[j, 1] + BOUND_TOL_CODED:
            outside_bounds.append(name)
        if abs(z[0, j]) > 1.0 + BOUND_TOL_CODED:
            outside_fit.append(name)
    A, b = problem.constraints_coded()
    on_cons = []
    if A.shape[0]:
        slack = b - A @ z[0]
        on_cons = list(dict.fromkeys(c.text for c, s in zip(problem.constraints, slack)
                                     if abs(s) <= CONSTRAINT_TOL_CODED))
    responses = {}
    for m in problem.models:
        p = m.predict_intervals(x, alpha)
        responses[m.response] = ResponsePrediction(float(p.mean[0]), float(p.ci_low[0]), float(p.ci_high[0]),
                                                   float(p.pi_low[0]), float(p.pi_high[0]))
    hull = hull if hull is not None else HullTest(ev, problem.design_points)
    return Solution(
        factors={n: float(v) for n, v in zip(names, x[0])},
        responses=responses,
        desirability={g.name: float(d[0, i]) for i, g in enumerate(problem.goals)},
        overall=float(D[0]), on_bound=tuple(on_bound), on_constraint=tuple(on_cons),
        outside_bounds=tuple(outside_bounds), outside_fitted_range=tuple(outside_fit),
        outside_design_hull=hull.inside(z) is False if hull.tri is not None else None, source=source)
