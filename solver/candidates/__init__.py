"""Candidate physical effects for calibration (issue 13): a registry, one module per candidate.

Each module defines ``EFFECT``, an ``EffectSpec``: what the effect models and its parameter(s),
each a field of ``solver.SolverParams`` with physical bounds, their source or argument, and the
value that switches the effect off -- today's default in solver/params.toml, at which the solver
is exactly today's. This is the calibration's view of an effect (what ``rsm calibrate`` may fit);
the physics of a mechanism goes in the solver's own extension point (``solver/effects``, whose
specs the registry includes). The modules here are pure parameter maps onto existing fields with
no mechanism of their own; an effect of the same name in ``solver/effects`` replaces one here.

``registry()`` -> {name: EffectSpec}; ``apply(name, values, params=None)`` -> SolverParams. A module
without an ``EFFECT`` EffectSpec (with at least one parameter), or repeating another's name, is refused
in one line naming its file (SolverInputError, which the CLI reports as bad input), as is a
parameter whose ``off`` is not the field's value in solver/params.toml or that names no solver
parameter. So a new candidate is one new file here, and this folder does not take part in the solver's
source fingerprint, so adding one keeps every stored run.
"""
from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path

from ..effects import EffectSpec, ParameterSpec, set_values  # noqa: F401  (the specs candidate modules use)
from ..effects import _shown   # a module's file as the refusals show it (one rule for both registries)
from ..interface import SolverInputError


def registry() -> dict[str, EffectSpec]:
    """Every candidate by name: this package's modules (in name order), then the specs of the
    solver's physics effects (``solver.effects.registry()``, where that registry exists), which
    replace a candidate of the same name here: the effect with the mechanism is the one to fit."""
    found, files = {}, {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        where = _shown(Path(info.module_finder.path) / f"{info.name}.py")
        effect = getattr(importlib.import_module(f"{__name__}.{info.name}"), "EFFECT", None)
        if not isinstance(effect, EffectSpec) or not effect.parameters:
            raise SolverInputError(f"candidate {where} defines no EFFECT = EffectSpec(name, models, "
                                   "(ParameterSpec(...), ...)) with at least one parameter")
        if effect.name in found:
            raise SolverInputError(f"candidate {where} has the name {effect.name!r} of {files[effect.name]}")
        _check_off_values(effect, where)
        found[effect.name], files[effect.name] = effect, where
    try:
        from .. import effects as physics
    except ImportError:
        physics = None
    if physics is not None and hasattr(physics, "registry"):
        found.update(physics.registry())
    return dict(sorted(found.items()))


def _check_off_values(effect: EffectSpec, where: str) -> None:
    """A parameter map's ``off`` is the field's value in solver/params.toml (at off the model is
    today's, and the loop starts there): another value, or a field the solver lacks, is refused."""
    from ..params import load_params

    defaults = load_params()
    for q in effect.parameters:
        if not hasattr(defaults, q.field):
            raise SolverInputError(f"candidate {where}: {q.field} is not a solver parameter (solver/params.toml)")
        if q.off != getattr(defaults, q.field):
            raise SolverInputError(f"candidate {where}: {q.field} off = {q.off!r} is not its value in "
                                   f"solver/params.toml ({getattr(defaults, q.field)!r}); at off the model must be today's")


def apply(name: str, values, params=None):
    """``params`` (default: solver/params.toml) with effect ``name`` set to ``values`` (one per parameter)."""
    effects = registry()
    if name not in effects:
        raise SolverInputError(f"unknown effect {name!r} (known: {', '.join(effects)})")
    return set_values(effects[name], values, params)
