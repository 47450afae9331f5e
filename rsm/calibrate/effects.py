"""A candidate physical effect as the calibration sees it: named parameters with physical bounds
and the value that switches the effect off, mapped onto the predictor's parameters.

An effect is a pure parameter map: its parameter values become overrides (name -> value) of the
model's parameters (for the FE solver, fields of ``solver.SolverParams``). At the off values the
overrides are the model's own defaults, so the model with the effect off is the model without it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import RsmInputError


@dataclass(frozen=True)
class EffectParameter:
    """One fitted parameter: the model parameter it sets, its bounds and its off value."""

    name: str                 # the model parameter it overrides (e.g. a SolverParams field)
    low: float
    high: float
    off: float                # the value at which the effect is absent (the model's default)
    unit: str = ""
    source: str = ""          # where the bounds come from (paper, literature, argument)
    choices: tuple[float, ...] = ()   # a discrete parameter takes only these values (fitted by trying each)

    def __post_init__(self):
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
            raise RsmInputError(f"effect parameter {self.name}: bounds [{self.low}, {self.high}] are not an interval")
        if not self.low <= self.off <= self.high:
            raise RsmInputError(f"effect parameter {self.name}: off value {self.off} is outside its bounds")
        if self.choices and self.off not in self.choices:
            raise RsmInputError(f"effect parameter {self.name}: off value {self.off} is not one of its choices")


@dataclass(frozen=True)
class Effect:
    """A named mechanism with its parameters."""

    name: str
    meaning: str
    parameters: tuple[EffectParameter, ...]

    def overrides(self, values) -> dict:
        """The model parameters this effect sets at ``values`` (one per parameter, in order)."""
        return {p.name: float(v) for p, v in zip(self.parameters, values, strict=True)}

    def off_values(self) -> tuple[float, ...]:
        return tuple(p.off for p in self.parameters)

    @property
    def discrete(self) -> bool:
        """True when every parameter is discrete (an effect mixing both kinds is refused)."""
        kinds = {bool(p.choices) for p in self.parameters}
        if len(kinds) > 1:
            raise RsmInputError(f"effect {self.name} mixes discrete and continuous parameters")
        return kinds == {True}

    def assignments(self) -> list[dict]:
        """A discrete effect's possible settings other than off (name -> value)."""
        import itertools

        combos = itertools.product(*(p.choices for p in self.parameters))
        return [dict(zip((p.name for p in self.parameters), c)) for c in combos if c != self.off_values()]


def from_solver_effect(spec) -> Effect:
    """A ``solver.candidates`` EffectSpec as the loop's Effect (the same fields, bounds and off values)."""
    return Effect(spec.name, spec.models, tuple(
        EffectParameter(p.field, p.low, p.high, p.off, p.unit, p.source, tuple(p.choices)) for p in spec.parameters))
