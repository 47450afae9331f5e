"""An optimisation problem: fitted models, search bounds, goals and linear constraints, checked
for contradictions before any search starts."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import linprog

from ..errors import RsmInputError
from ..factors import Factor
from ..constraints import LinearConstraint, parse_constraint
from .goals import EQUAL_TOLERANCE, Bound, Goal

if TYPE_CHECKING:  # importing rsm.fit at run time would pull in statsmodels for nothing
    from ..fit.model import FittedModel

@dataclass(frozen=True)
class GoalSpec:
    """A goal as the user wrote it, before weights and importances are attached."""

    name: str
    kind: str
    lower: float | None       # None, with upper: Design-Expert's default limits (see default_limits)
    upper: float | None
    target: float | None = None

    def __post_init__(self):
        if (self.lower is None) != (self.upper is None):
            raise RsmInputError(f"goal {self.name}: give both limits or neither")
        if self.kind == "equal":
            if self.lower is not None:
                raise RsmInputError(f"goal {self.name}: an equal goal takes one value (NAME=equal:VALUE), not limits")
            if self.target is None or not np.isfinite(self.target):
                raise RsmInputError(f"goal {self.name}: an equal goal needs a finite value")
        elif self.lower is not None:
            Goal(self.name, self.kind, self.lower, self.upper, self.target)  # the same checks, at once
        elif self.kind == "target" and (self.target is None or not np.isfinite(self.target)):
            raise RsmInputError(f"goal {self.name}: a target goal needs a finite target value")


def default_limits(goal: GoalSpec, models: dict, factors) -> tuple[float, float]:
    """Design-Expert's limits for a goal given without them: a response's observed range (its
    fitted runs' smallest and largest values), a factor's fitted range."""
    for f in factors:
        if f.name == goal.name:
            return float(f.low), float(f.high)
    observed = models[goal.name].observed_range
    if observed is None:
        raise RsmInputError(f"goal {goal.name}={'target:T' if goal.kind == 'target' else goal.kind} needs its limits "
                            f"(NAME=GOAL:LOW:HIGH): the fit file does not record {goal.name}'s observed range "
                            "(it was written by an older rsm fit; refit to get it)")
    if not observed[0] < observed[1]:
        raise RsmInputError(f"goal {goal.name}: every fitted run has {goal.name} = {observed[0]:g}, so its observed "
                            "range gives no limits; give them (NAME=GOAL:LOW:HIGH)")
    if goal.kind == "target" and not observed[0] < goal.target < observed[1]:
        raise RsmInputError(f"goal {goal.name}: the target {goal.target:g} lies outside {goal.name}'s observed range "
                            f"{observed[0]:g} to {observed[1]:g}, the default limits; give them "
                            "(NAME=target:LOW:TARGET:HIGH)")
    return observed


@dataclass(frozen=True, eq=False)
class OptimisationProblem:
    """Everything the search needs. Bounds are aligned with ``factors``; goals are ordered
    responses first (in model order), then factor goals."""

    factors: tuple[Factor, ...]          # the fitted (design) ranges
    models: tuple[FittedModel, ...]
    bounds: tuple[Bound, ...]
    goals: tuple[Goal, ...]
    constraints: tuple[LinearConstraint, ...] = ()
    allow_extrapolation: bool = False
    design_points: np.ndarray | None = None  # (n_runs, n_factors), actual units, for the hull check
    warnings: tuple[str, ...] = field(default=())
    default_goals: tuple[str, ...] = ()      # factors whose in_range goal is implied by their bound
    observed_limits: tuple[str, ...] = ()    # goals given without limits: Design-Expert's defaults (default_limits)
    factor_sd: tuple[tuple[str, float], ...] = ()  # (factor, sd) of the errors POE goals propagate (rsm.fit.poe)

    @property
    def factor_names(self) -> list[str]:
        return [f.name for f in self.factors]

    @property
    def fixed_factors(self) -> dict[str, float]:
        """Factors held at one value by an ``equal`` goal: name -> value (actual units)."""
        return {g.name: g.target for g in self.goals if g.kind == "equal"}

    @property
    def free_factor_names(self) -> list[str]:
        """The factors the search moves (every factor not held by an equal goal)."""
        fixed = self.fixed_factors
        return [n for n in self.factor_names if n not in fixed]

    def box_coded(self) -> np.ndarray:
        """(n_factors, 2) the search's box in coded units: the bounds, and a held factor's value as
        both ends."""
        box = self.bounds_coded()
        for i, f in enumerate(self.factors):
            if f.name in self.fixed_factors:
                box[i] = f.code(self.fixed_factors[f.name])
        return box

    @property
    def response_names(self) -> list[str]:
        return [m.response for m in self.models]

    @property
    def poe_names(self) -> list[str]:
        """The responses whose propagation of error a goal is on (``force_N.poe``), in goal order."""
        return [poe_response(g.name) for g in self.goals if poe_response(g.name)]

    def bounds_coded(self) -> np.ndarray:
        """(n_factors, 2) bounds in coded units."""
        return np.array([[f.code(b.low), f.code(b.high)] for f, b in zip(self.factors, self.bounds)], dtype=float)

    def constraints_coded(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, b) with A z <= b in coded units z."""
        k = len(self.factors)
        if not self.constraints:
            return np.zeros((0, k)), np.zeros(0)
        centre = np.array([f.centre for f in self.factors])
        half = np.array([f.half_range for f in self.factors])
        A = np.array([c.coefs for c in self.constraints], dtype=float)
        b = np.array([c.rhs for c in self.constraints], dtype=float)
        return A * half, b - A @ centre

    def replace_goal(self, goal: Goal) -> "OptimisationProblem":
        goals = tuple(goal if g.name == goal.name else g for g in self.goals)
        return _replace(self, goals=goals)

    def replace_bound(self, bound: Bound) -> "OptimisationProblem":
        """A copy with one factor's bound changed (and its implied in_range goal with it)."""
        bounds = tuple(bound if b.name == bound.name else b for b in self.bounds)
        goals = self.goals
        if bound.name in self.default_goals:
            goals = tuple(Goal(g.name, "in_range", bound.low, bound.high, on_factor=True) if g.name == bound.name
                          else g for g in goals)
        return _replace(self, bounds=bounds, goals=goals)

    def to_dict(self) -> dict:
        names = self.factor_names
        return {
            "factors": [f.to_dict() for f in self.factors],
            "responses": self.response_names,
            "goals": [g.to_dict() | ({"implied_by_bound": True} if g.name in self.default_goals else {})
                      | ({"limits": "observed range" if g.name in self.response_names else "fitted range"}
                         if g.name in self.observed_limits else {})
                      for g in self.goals],
            "bounds": [b.to_dict() for b in self.bounds],
            "constraints": [c.to_dict(names) for c in self.constraints],
            "allow_extrapolation": self.allow_extrapolation,
        }


def _replace(problem: OptimisationProblem, **changes) -> OptimisationProblem:
    from dataclasses import replace
    new = replace(problem, **changes)
    check_problem(new)
    return new


# A bound may exceed the fitted range by this fraction of the range before it counts as
# extrapolation: ranges typed with fewer digits (3.14 vs pi) must not trip the check.
RANGE_SLACK = 1e-9
# A bound narrower than this fraction of the fitted range collapses to a point in coded units (the
# search's own bounds would be equal).
MIN_CODED_WIDTH = 1e-9


def check_problem(problem: OptimisationProblem) -> None:
    """Raise RsmInputError when the problem contradicts itself or leaves the fitted region
    without permission; a changed bound is re-checked the same way."""
    fixed = problem.fixed_factors
    for f in problem.factors:
        if f.name in fixed:
            tol = RANGE_SLACK * (f.high - f.low)
            value = fixed[f.name]
            if not f.low - tol <= value <= f.high + tol and not problem.allow_extrapolation:
                raise RsmInputError(f"goal {f.name}=equal:{value:g} lies outside the fitted range {f.low:g}:{f.high:g}; "
                                    "the models would extrapolate (pass --allow-extrapolation to hold it there anyway)")
    for f, b in zip(problem.factors, problem.bounds):
        tol = RANGE_SLACK * (f.high - f.low)
        if not (b.high - b.low) > MIN_CODED_WIDTH * (f.high - f.low):
            raise RsmInputError(f"bound {b.name}={b.low:g}:{b.high:g} is narrower than {MIN_CODED_WIDTH:g} of the "
                                f"fitted range {f.low:g}:{f.high:g}; the search cannot resolve it")
        if (b.low < f.low - tol or b.high > f.high + tol) and not problem.allow_extrapolation:
            raise RsmInputError(f"bound {b.name}={b.low:g}:{b.high:g} reaches outside the fitted range "
                                f"{f.low:g}:{f.high:g}; the models would extrapolate (pass --allow-extrapolation "
                                f"to search there anyway)")
    if problem.constraints:
        A, b = problem.constraints_coded()
        box = problem.box_coded()
        res = linprog(np.zeros(A.shape[1]), A_ub=A, b_ub=b, bounds=[tuple(r) for r in box], method="highs")
        if res.status == 2:
            texts = "; ".join(dict.fromkeys(c.text for c in problem.constraints))
            held = f" with {', '.join(f'{n} = {v:g}' for n, v in fixed.items())} held" if fixed else ""
            raise RsmInputError(f"no point within the bounds{held} satisfies the constraint(s): {texts}")


POE_SUFFIX = ".poe"


def poe_response(name: str) -> str | None:
    """``force_N.poe`` -> ``force_N`` (a goal on that response's propagation of error); else None."""
    return name[: -len(POE_SUFFIX)] if name.endswith(POE_SUFFIX) else None


def build_optimisation_problem(models: dict[str, FittedModel], goals: list[GoalSpec], *,
                  bounds: list[Bound] = (), weights: dict[str, tuple[float, float]] | None = None,
                  importances: dict[str, int] | None = None, constraints: list[str] = (),
                  allow_extrapolation: bool = False, design_points=None,
                  factor_sd: dict[str, float] | None = None) -> OptimisationProblem:
    """Assemble and check a problem. ``weights`` maps a goal's name to (r1, r2); one weight for
    min/max goals is given as (r, r). Factor bounds default to a factor goal's limits (within the
    fitted range unless extrapolation is allowed), else to the fitted range; every factor without
    a goal gets Design-Expert's default ``in_range`` goal over its bound. A goal on ``R.poe`` is on
    response R's propagation of error for the factor errors ``factor_sd`` (factor -> sd, actual
    units; rsm.fit.poe), Design-Expert's "minimise POE" for a robust setting."""
    weights = dict(weights or {})
    importances = dict(importances or {})
    if not models:
        raise RsmInputError("the fit file holds no models")
    model_list = list(models.values())
    factors = tuple(model_list[0].factors)
    names = [f.name for f in factors]
    for m in model_list[1:]:
        if [(f.name, f.low, f.high) for f in m.factors] != [(f.name, f.low, f.high) for f in factors]:
            raise RsmInputError(f"models {model_list[0].response} and {m.response} use different factors or "
                                f"ranges; optimise models fitted on the same design")
    responses = [m.response for m in model_list]
    clash = set(names) & set(responses)
    if clash:
        raise RsmInputError(f"{', '.join(sorted(clash))} is both a factor and a response")

    factor_sd = dict(factor_sd or {})
    by_name: dict[str, GoalSpec] = {}
    observed_limits = []
    poe_goals = []
    for g in goals:
        base = poe_response(g.name)
        if base is not None:
            _check_poe_goal(g, base, models, factor_sd)
            poe_goals.append(g.name)
        elif g.name not in names and g.name not in responses:
            raise RsmInputError(f"goal on unknown name {g.name!r} (responses: {', '.join(responses)}; "
                                f"factors: {', '.join(names)})")
        if g.name in by_name:
            raise RsmInputError(f"two goals for {g.name}")
        if g.kind == "equal":
            if g.name not in names:
                raise RsmInputError(f"goal {g.name}=equal: an equal goal holds a factor at a value; for a response "
                                    f"use target (e.g. {g.name}=target:{g.target:g})")
            f = factors[names.index(g.name)]
            tol = EQUAL_TOLERANCE * (f.high - f.low)
            by_name[g.name] = Goal(g.name, "equal", g.target - tol, g.target + tol, g.target, on_factor=True)
            continue
        if g.lower is None:
            g = GoalSpec(g.name, g.kind, *default_limits(g, models, factors), g.target)
            observed_limits.append(g.name)
        by_name[g.name] = g
    equal = {n for n, g in by_name.items() if g.kind == "equal"}
    if not any(n in responses or n in poe_goals for n in by_name):
        raise RsmInputError(f"give a goal for at least one response ({', '.join(responses)}), "
                            f"e.g. --goal {responses[0]}=min:LOW:HIGH")
    for what, table in (("weight", weights), ("importance", importances)):
        for n in table:
            if n not in names and n not in responses and n not in poe_goals:
                raise RsmInputError(f"{what} for unknown name {n!r}")
            if n not in by_name:
                raise RsmInputError(f"{what} for {n} but {n} has no --goal")
            if n in equal:
                raise RsmInputError(f"{what} for {n}: an equal goal holds the factor and takes no {what}")

    bound_by: dict[str, Bound] = {}
    for b in bounds:
        if b.name not in names:
            if b.name in responses:
                raise RsmInputError(f"bound on response {b.name}: bounds are for factors; give the response "
                                    f"a --goal (e.g. in_range) instead")
            raise RsmInputError(f"bound on unknown factor {b.name!r} (factors: {', '.join(names)})")
        if b.name in bound_by:
            raise RsmInputError(f"two bounds for {b.name}")
        if b.name in equal:
            raise RsmInputError(f"bound on {b.name}: its equal goal holds it at {by_name[b.name].target:g}; give "
                                "one or the other")
        bound_by[b.name] = b

    full_bounds = []
    for f in factors:
        if f.name in bound_by:
            full_bounds.append(bound_by[f.name])
        elif f.name in equal:
            # a held factor is not searched; its bound is the fitted range (reaching out to the value
            # when extrapolation is allowed), so plots and reports keep a range to show
            v = by_name[f.name].target
            full_bounds.append(Bound(f.name, min(f.low, v), max(f.high, v)))
        elif f.name in by_name:
            # a factor goal's limits narrow the search; without --allow-extrapolation they do not
            # widen it beyond the fitted range (the goal's d still uses its own limits)
            g = by_name[f.name]
            low, high = (g.lower, g.upper) if allow_extrapolation else (max(g.lower, f.low), min(g.upper, f.high))
            if not low < high:
                raise RsmInputError(f"goal limits of factor {f.name} ({g.lower:g}-{g.upper:g}) lie outside its "
                                    f"fitted range {f.low:g}-{f.high:g}")
            full_bounds.append(Bound(f.name, low, high))
        else:
            full_bounds.append(Bound(f.name, f.low, f.high))

    built = []
    for name in responses + poe_goals + names:
        on_factor = name in names
        if name in by_name:
            g = by_name[name]
            if name in equal:   # already the goal itself, its band set from the factor's range
                built.append(g)
                continue
            r1, r2 = weights.get(name, (1.0, 1.0))
            if g.kind != "target" and r1 != r2:
                raise RsmInputError(f"weight of {name}: two weights (R1:R2) only apply to a target goal")
            if g.kind == "in_range" and name in weights:
                raise RsmInputError(f"weight of {name}: an in_range goal has no shape weight")
            built.append(Goal(name, g.kind, g.lower, g.upper, g.target, r1, r2,
                              importances.get(name, 3), on_factor))
        elif on_factor:
            b = full_bounds[names.index(name)]
            built.append(Goal(name, "in_range", b.low, b.high, on_factor=True))

    warnings = []
    for f, b in zip(factors, full_bounds):
        tol = RANGE_SLACK * (f.high - f.low)
        if f.name in equal:
            v = by_name[f.name].target
            if (v < f.low - tol or v > f.high + tol) and allow_extrapolation:
                warnings.append(f"warning: {f.name} is held at {v:g}, outside the fitted range {f.low:g}:{f.high:g}; "
                                "predictions there are extrapolations")
            continue
        if (b.low < f.low - tol or b.high > f.high + tol) and allow_extrapolation:
            warnings.append(f"warning: bound {b.name}={b.low:g}:{b.high:g} extends beyond the fitted range "
                            f"{f.low:g}:{f.high:g}; predictions there are extrapolations")

    cons = []
    for text in constraints:
        cons.extend(parse_constraint(text, names))

    pts = None
    if design_points is not None:
        pts = np.asarray(design_points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != len(names):
            raise RsmInputError(f"design points must have one column per factor ({', '.join(names)})")
    defaults = tuple(n for n in names if n not in by_name)
    problem = OptimisationProblem(factors, tuple(model_list), tuple(full_bounds), tuple(built), tuple(cons),
                      allow_extrapolation, pts, tuple(warnings), defaults, tuple(observed_limits),
                      tuple((n, float(factor_sd[n])) for n in names if n in factor_sd))
    check_problem(problem)
    return problem


def _check_poe_goal(goal: GoalSpec, response: str, models: dict, factor_sd: dict) -> None:
    """A goal on ``response.poe`` needs that response, fitted on its own scale, factor errors to
    propagate (--factor-sd) and its limits (a POE has no observed range to default to)."""
    if response not in models:
        raise RsmInputError(f"goal {goal.name}: {response} is not a response of the fit "
                            f"({', '.join(models)})")
    if not factor_sd:
        raise RsmInputError(f"goal {goal.name} is on the propagation of error: give the factors' errors with "
                            "--factor-sd FACTOR=SD")
    if models[response].scale != "identity":
        raise RsmInputError(f"goal {goal.name}: {response} is fitted on the {models[response].scale} scale; "
                            "propagation of error is for responses fitted on their own scale")
    if goal.kind == "equal":
        raise RsmInputError(f"goal {goal.name}=equal: an equal goal holds a factor; use target for a POE")
    if goal.lower is None:
        raise RsmInputError(f"goal {goal.name} needs its limits, e.g. {goal.name}=min:LOW:HIGH in the response's "
                            "units (a POE has no observed range to default to)")
