"""Candidate physical effects for calibration (issue 13): a registry, one module per candidate.

Each module defines ``EFFECT``, an ``EffectSpec``: what the effect models and its parameter(s),
each a field of ``solver.SolverParams`` with physical bounds, their source or argument, and the
value that switches the effect off -- today's default in solver/params.toml, at which the solver
is exactly today's. This is the calibration's view of an effect (what ``rsm calibrate`` may fit);
the physics of a mechanism the solver lacks goes in the solver's own extension point (a module
that changes the built system), and its candidate spec here. The candidates registered today are
pure parameter maps onto EXISTING fields; mechanisms the solver does not have yet (grip
compliance in series, the stalk's eccentricity from the twist axis, the fruit's weight,
rate-dependent layer strength, ...) need solver changes and are not registered until they exist.

``registry()`` -> {name: EffectSpec}; ``apply(name, values, params=None)`` -> SolverParams.
"""
from __future__ import annotations

import dataclasses
import importlib
import pkgutil
from dataclasses import dataclass

from ..interface import SolverInputError


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter of an effect: the SolverParams field it sets and its physical range."""

    field: str                         # a field of solver.SolverParams
    low: float
    high: float
    off: float                         # today's default: the effect is absent
    unit: str
    source: str                        # where the bounds come from
    choices: tuple[float, ...] = ()    # a discrete parameter: the values it may take


@dataclass(frozen=True)
class EffectSpec:
    name: str
    models: str                        # what physical mechanism the effect stands for
    parameters: tuple[ParameterSpec, ...]


def registry() -> dict[str, EffectSpec]:
    """Every candidate by name: this package's modules (in name order), then the specs of the
    solver's physics effects (``solver.effects.registry()``, where that registry exists), which
    replace a candidate of the same name here: the effect with the mechanism is the one to fit."""
    found = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        effect = importlib.import_module(f"{__name__}.{info.name}").EFFECT
        if effect.name in found:  # pragma: no cover - a packaging mistake
            raise RuntimeError(f"effect {effect.name} is registered twice")
        found[effect.name] = effect
    try:
        from .. import effects as physics
    except ImportError:
        physics = None
    if physics is not None and hasattr(physics, "registry"):
        found.update(physics.registry())
    return dict(sorted(found.items()))


def apply(name: str, values, params=None):
    """``params`` (default: solver/params.toml) with effect ``name`` set to ``values`` (one per parameter)."""
    from ..params import load_params

    effects = registry()
    if name not in effects:
        raise SolverInputError(f"unknown effect {name!r} (known: {', '.join(effects)})")
    spec = effects[name]
    values = tuple(values)
    if len(values) != len(spec.parameters):
        raise SolverInputError(f"effect {name} takes {len(spec.parameters)} value(s), got {len(values)}")
    base = params if params is not None else load_params()
    changes = {}
    for p, v in zip(spec.parameters, values):
        v = float(v)
        if not p.low <= v <= p.high or (p.choices and v not in p.choices):
            raise SolverInputError(f"effect {name}: {p.field} = {v:g} is outside its bounds [{p.low:g}, {p.high:g}]")
        changes[p.field] = v
    # through load_params' checks, so an effect can never build parameters the solver refuses
    return load_params({**dataclasses.asdict(base), **changes})
