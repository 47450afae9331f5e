"""FE surrogate of the apple fruit-stalk-branch system with a cohesive abscission layer.

Public API: ``simulate(inputs, params=None, fidelity="default") -> RunResult``,
``load_params(overrides=None) -> SolverParams``, ``SOLVER_VERSION``, and the names ``rsm.runs``
reads: ``INPUT_NAMES``, ``OUTPUT_NAMES``, ``INPUT_TYPE``.
"""
from .interface import (FIDELITIES, INPUT_NAMES, INPUT_TYPE, OUTCOMES, OUTPUT_NAMES, STATUSES, LoadCase, RunResult,
                        SolverInputError)

SOLVER_VERSION = "0.1.0"

_MODEL_EXPORTS = ("SolverParams", "load_params", "simulate")


def __getattr__(name):
    # the physics (solver.model, with scipy and scikit-fem) loads on first use, so importing the
    # contract -- as the CLI does for SolverInputError -- stays cheap
    if name in _MODEL_EXPORTS:
        try:
            from . import model
        except AttributeError as exc:   # raised out of __getattr__ it would read "cannot import name"
            raise ImportError(f"solver.model failed to import: {exc}") from exc

        return getattr(model, name)
    raise AttributeError(f"module 'solver' has no attribute {name!r}")

__all__ = ["FIDELITIES", "INPUT_NAMES", "INPUT_TYPE", "OUTPUT_NAMES", "OUTCOMES", "STATUSES", "LoadCase", "RunResult", "SolverInputError",
           "SOLVER_VERSION", "SolverParams", "load_params", "simulate"]
