"""One-at-a-time sweeps: vary one goal's limit, weight or importance (or a factor's bound) and
record where the optimum goes."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import RsmInputError
from ..factors import parse_number
from .goals import Bound
from .optimiser import optimise
from .problem import OptimisationProblem
from .result import Solution
from .search import SearchSettings

PARAMS = ("lower", "upper", "target", "weight", "weight_low", "weight_high", "importance", "value")
MAX_STEPS = 101


@dataclass(frozen=True)
class SweepSpec:
    """``NAME.PARAM=START:STOP:STEPS``: ``steps`` evenly spaced values from start to stop."""

    name: str
    param: str
    start: float
    stop: float
    steps: int

    @property
    def values(self) -> np.ndarray:
        return np.linspace(self.start, self.stop, self.steps)

    @property
    def label(self) -> str:
        return f"{self.name}.{self.param}"


@dataclass(frozen=True)
class SweepPoint:
    value: float
    best: Solution
    n_solutions: int


@dataclass(frozen=True)
class SweepResult:
    spec: SweepSpec
    points: tuple[SweepPoint, ...]

    def to_dict(self) -> dict:
        return {"parameter": self.spec.label, "name": self.spec.name, "param": self.spec.param,
                "values": [p.value for p in self.points],
                "results": [{"value": p.value, "n_solutions": p.n_solutions, "best": p.best.to_dict()}
                            for p in self.points]}


def parse_sweep(spec: str) -> SweepSpec:
    example = "time_s.upper=1.0:1.6:7 or force_N.importance=1:5:5"
    if "=" not in spec or "." not in spec.split("=", 1)[0]:
        raise RsmInputError(f"sweep {spec!r} must be NAME.PARAM=START:STOP:STEPS, e.g. {example}")
    lhs, rhs = spec.split("=", 1)
    name, param = lhs.strip().rsplit(".", 1)
    if param not in PARAMS:
        raise RsmInputError(f"sweep {spec!r}: parameter must be one of {', '.join(PARAMS)}, not {param!r}")
    parts = rhs.split(":")
    if len(parts) != 3:
        raise RsmInputError(f"sweep {spec!r} must be NAME.PARAM=START:STOP:STEPS, e.g. {example}")
    start = parse_number(parts[0], f"sweep {lhs} start")
    stop = parse_number(parts[1], f"sweep {lhs} stop")
    steps_f = parse_number(parts[2], f"sweep {lhs} steps")
    if steps_f != int(steps_f) or not 2 <= steps_f <= MAX_STEPS:
        raise RsmInputError(f"sweep {spec!r}: STEPS must be a whole number from 2 to {MAX_STEPS}")
    if start == stop:
        raise RsmInputError(f"sweep {spec!r}: start and stop are equal")
    return SweepSpec(name.strip(), param, start, stop, int(steps_f))


def swept_problem(problem: OptimisationProblem, spec: SweepSpec, value: float) -> OptimisationProblem:
    """The problem with the swept parameter set to ``value`` (checked like any problem)."""
    goal = next((g for g in problem.goals if g.name == spec.name), None)
    if goal is None:
        responses = [g.name for g in problem.goals if g.name not in problem.default_goals]
        known = f"goals: {', '.join(responses) or 'none'}"
        if problem.default_goals:  # a factor without its own goal can still have its bound swept
            known += f"; factors: {', '.join(problem.default_goals)}"
        raise RsmInputError(f"sweep {spec.label}: {spec.name!r} has no goal ({known})")
    if spec.name in problem.default_goals:
        # a factor without its own goal: its limits are its search bound
        if spec.param not in ("lower", "upper"):
            raise RsmInputError(f"sweep {spec.label}: factor {spec.name} has no --goal, so only its lower and "
                                f"upper bound can be swept")
        b = next(b for b in problem.bounds if b.name == spec.name)
        low, high = (value, b.high) if spec.param == "lower" else (b.low, value)
        return problem.replace_bound(Bound(spec.name, float(low), float(high)))
    if goal.kind == "equal" and spec.param != "value":
        raise RsmInputError(f"sweep {spec.label}: {spec.name} is held by an equal goal; sweep its value "
                            f"({spec.name}.value=START:STOP:STEPS)")
    if spec.param == "value" and goal.kind != "equal":
        raise RsmInputError(f"sweep {spec.label}: only an equal goal has a value; the goal of {spec.name} is {goal.kind}")
    if spec.param == "target" and goal.kind != "target":
        raise RsmInputError(f"sweep {spec.label}: the goal of {spec.name} is {goal.kind}, which has no target")
    if spec.param in ("weight", "weight_low", "weight_high") and goal.kind == "in_range":
        raise RsmInputError(f"sweep {spec.label}: an in_range goal has no weight")
    if spec.param in ("weight_low", "weight_high") and goal.kind != "target":
        raise RsmInputError(f"sweep {spec.label}: only a target goal has weight_low and weight_high; use weight")
    try:
        new_goal = goal.with_param(spec.param, value)
    except RsmInputError as exc:
        raise RsmInputError(f"sweep {spec.label}={value:g}: {exc}") from None
    return problem.replace_goal(new_goal)


def run_sweep(problem: OptimisationProblem, spec: SweepSpec, settings: SearchSettings = SearchSettings(),
              progress=None) -> SweepResult:
    """Re-optimise at every value. Every swept problem is built (and checked) before the first
    search, so a contradictory value fails at once rather than after minutes."""
    problems = []
    for value in spec.values:
        if not math.isfinite(value):
            raise RsmInputError(f"sweep {spec.label}: value {value} is not finite")
        try:
            problems.append((float(value), swept_problem(problem, spec, float(value))))
        except RsmInputError as exc:
            msg = str(exc)
            raise RsmInputError(msg if msg.startswith("sweep") else f"sweep {spec.label}={value:g}: {msg}") from None
    points = []
    for value, p in problems:
        res = optimise(p, settings)
        points.append(SweepPoint(value, res.best, len(res.solutions)))
        if progress is not None:
            progress()
    return SweepResult(spec, tuple(points))
