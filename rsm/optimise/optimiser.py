"""The public entry points: optimise a problem, and describe a given point the same way."""
from __future__ import annotations

import numpy as np

from ..errors import RsmInputError
from .evaluate import Evaluator
from .problem import OptimisationProblem
from .result import HullTest, OptimisationResult, Solution, describe
from .search import SearchSettings, search


def optimise(problem: OptimisationProblem, settings: SearchSettings = SearchSettings()) -> OptimisationResult:
    """Search for the largest D; distinct solutions best first."""
    ev = Evaluator(problem)
    candidates, info = search(problem, settings, ev)
    hull = HullTest(ev, problem.design_points)
    sols = tuple(describe(problem, ev, c.z_coded, c.source, hull) for c in candidates)
    return OptimisationResult(problem, sols, info["sample_points"], info["sample_fraction_at_best"], settings.seed)


def evaluate_at(problem: OptimisationProblem, point: dict[str, float]) -> Solution:
    """Describe a point given in actual units (e.g. a published optimum). Points outside the
    bounds are evaluated too: their factors' in_range desirability is then 0, and the flags say so."""
    names = problem.factor_names
    unknown = set(point) - set(names)
    if unknown or set(names) - set(point):
        raise RsmInputError(f"a point needs exactly the factors {', '.join(names)}")
    ev = Evaluator(problem)
    x = np.array([[point[n] for n in names]], dtype=float)
    return describe(problem, ev, ev.encode(x)[0], "at")
