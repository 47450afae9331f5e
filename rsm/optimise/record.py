"""What ``rsm optimise --json`` wrote, read back as typed objects: the goals, bounds, solutions and
given points of an optimisation, without the fitted models (the fit file is ``fit_path``)."""
from __future__ import annotations

from dataclasses import dataclass, field

from ..factors import Factor, factors_from_dicts
from ..format import finite
from .goals import Bound, Goal
from .result import Solution


@dataclass(frozen=True)
class GivenPoint:
    """A point the user gave (``--at``), described as a solution, and its D minus the best D."""

    label: str
    solution: Solution
    difference_from_best: float | None


@dataclass(frozen=True)
class OptimisationRecord:
    fit_path: str | None
    factors: tuple[Factor, ...]
    goals: tuple[Goal, ...]
    bounds: tuple[Bound, ...]
    solutions: tuple[Solution, ...]          # best first
    at: tuple[GivenPoint, ...] = ()
    plot: str | None = None
    plot_factors: tuple[str, ...] | None = None
    document: dict = field(default_factory=dict, repr=False)  # the JSON as read (what to_dict gives back)

    @property
    def best(self) -> Solution | None:
        return self.solutions[0] if self.solutions else None

    @classmethod
    def from_dict(cls, d: dict) -> "OptimisationRecord":
        at = tuple(GivenPoint(str(a.get("label", "")), Solution.from_dict(a), finite(a.get("difference_from_best")))
                   for a in d.get("at") or ())
        pf = d.get("plot_factors")
        return cls(d.get("fit_path"), tuple(factors_from_dicts(d.get("factors") or ())),
                   tuple(Goal.from_dict(g) for g in d.get("goals") or ()),
                   tuple(Bound.from_dict(b) for b in d.get("bounds") or ()),
                   tuple(Solution.from_dict(s) for s in d.get("solutions") or ()), at, d.get("plot"),
                   tuple(pf) if pf else None, dict(d))

    def to_dict(self) -> dict:
        return dict(self.document)

    def to_frame(self, table: str = "solutions"):
        """``solutions`` (best first) or ``at`` (the given points) as a DataFrame, one row each."""
        import pandas as pd

        if table == "solutions":
            return pd.DataFrame([s.to_row() for s in self.solutions])
        if table == "at":
            return pd.DataFrame([{"point": a.label, **a.solution.to_row(), "difference_from_best": a.difference_from_best}
                                 for a in self.at])
        raise ValueError(f"table must be solutions or at, not {table!r}")
