"""Derringer–Suich desirability optimisation of fitted response-surface models (``rsm optimise``).

    from rsm.fit.model import load_models
    from rsm.optimise import GoalSpec, build_optimisation_problem, optimise
    models = load_models("reports/fit.json")
    problem = build_optimisation_problem(models, [GoalSpec("force_N", "minimize", 5, 15),
                                     GoalSpec("time_s", "minimize", 0.7, 1.3)])
    result = optimise(problem)          # result.best.factors, result.best.overall, ...
"""
from ..constraints import LinearConstraint, parse_constraint  # noqa: F401
from .goals import Bound, Goal, parse_bound, parse_goal, parse_importance, parse_point, parse_weight  # noqa: F401
from .optimiser import evaluate_at, optimise  # noqa: F401
from .problem import GoalSpec, OptimisationProblem, build_optimisation_problem  # noqa: F401
from .result import OptimisationResult, ResponsePrediction, Solution  # noqa: F401
from .search import SearchSettings  # noqa: F401
