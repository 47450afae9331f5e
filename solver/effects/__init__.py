"""Physics effects: the extension point of the solver, one module per effect (issue 13).

An effect module defines

    EFFECT = EffectSpec(name, models, parameters)     # what it models, its parameters
    def apply(sysm, p, case) -> System: ...           # optional: the mechanism

``EFFECT.parameters`` are ``ParameterSpec``s: the solver parameter each one sets, its physical
bounds ``[low, high]`` with their source or argument, and the value ``off`` at which the effect
is absent and the solver is bit-identical to the base model. A parameter with ``declared=True``
belongs to the effect: ``solver.SolverParams`` gets it as a field, ``load_params`` gives it the
``off`` value as its default (params.toml may name it too), and ``load_params({name: value})`` /
``rsm solve --param name=value`` set it, checked against its bounds -- so adding an effect is
adding one file. A parameter with ``declared=False`` maps onto an existing field of
params.toml (the effect is a mechanism the base model already has, e.g. the damage viscosity).

``structure.build`` calls every effect's ``apply(sysm, p, case)`` in name order after the
model's own groups are built (``case``: the LoadCase, or None when the system is built without
one); a module that moves the geometry the others place their nodes on sets ``APPLY_ORDER = -1``
(default 0) to come before them. At its ``off`` value an effect returns ``sysm`` unchanged.
``apply`` may

- add element groups (solver.elements.ElementGroup) and nodes: ``sysm.with_elements(group,
  x0=...)``; each group's ``stored_energy`` and ``dissipation`` feed the energy ledger (a new
  dissipation name becomes a new entry of ``RunResult.energies_Nmm`` and enters the balance);
- change the geometry, the supports, the driven node or the existing groups
  (``dataclasses.replace`` on the frozen data).

Importing this package (as ``solver.params`` does) imports every effect module, so an effect
module imports only numpy and this package at its top; the solver's modules inside ``apply``.

The calibration's candidates (``solver/candidates``: parameter maps onto existing fields, with no
mechanism of their own) use the same ``ParameterSpec`` and ``EffectSpec``, so the loop treats
both alike.
"""
from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter of an effect: the solver parameter it sets and its physical range."""

    field: str                         # a solver parameter name (units in the name)
    low: float
    high: float
    off: float                         # the effect is absent (the base model, bit for bit)
    unit: str
    source: str                        # where the bounds come from
    choices: tuple[float, ...] = ()    # a discrete parameter: the values it may take
    declared: bool = False             # True: a new parameter the effect brings (default = off)


@dataclass(frozen=True)
class EffectSpec:
    name: str
    models: str                        # what physical mechanism the effect stands for
    parameters: tuple[ParameterSpec, ...]


def mechanism(name: str, models: str, field: str, low: float, high: float, off: float, unit: str,
              source: str) -> EffectSpec:
    """The EffectSpec of a new mechanism with one parameter of its own (``declared``)."""
    return EffectSpec(name, models, (ParameterSpec(field, low, high, off, unit, source, declared=True),))


def _shown(path: Path) -> str:
    """A module's file as messages show it: relative to the checkout when inside it."""
    root = Path(__file__).resolve().parents[2]
    try:
        return str(path.resolve().relative_to(root))
    except ValueError:
        return str(path)


@lru_cache(maxsize=1)
def _modules() -> tuple:
    """Every effect module in name order (a lower ``APPLY_ORDER``, default 0, first). A module that
    does not import, defines no ``EFFECT`` EffectSpec, declares a parameter without an ``apply`` (setting it would change nothing) or
    repeats another's name is refused in one line naming its file (SolverInputError)."""
    from ..interface import SolverInputError

    mods, files = [], {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        where = _shown(Path(info.module_finder.path) / f"{info.name}.py")
        try:
            module = importlib.import_module(f"{__name__}.{info.name}")
        except Exception as exc:  # noqa: BLE001 - any failure of an effect's import is told in one line
            raise SolverInputError(f"physics effect {where} cannot be imported: {type(exc).__name__}: "
                                   f"{str(exc).splitlines()[0] if str(exc) else ''}") from exc
        spec = getattr(module, "EFFECT", None)
        if not isinstance(spec, EffectSpec):
            raise SolverInputError(f"physics effect {where} defines no EFFECT = EffectSpec(...) (or mechanism(...))")
        declared = [q.field for q in spec.parameters if q.declared]
        if declared and not callable(getattr(module, "apply", None)):
            raise SolverInputError(f"physics effect {where} declares {', '.join(declared)} but defines no "
                                   "apply(sysm, p, case): setting it would change nothing")
        if spec.name in files:
            raise SolverInputError(f"physics effect {where} has the name {spec.name!r} of {files[spec.name]}")
        files[spec.name] = where
        mods.append(module)
    mods.sort(key=lambda m: (getattr(m, "APPLY_ORDER", 0), m.EFFECT.name))
    return tuple(mods)


def registry() -> dict:
    """Every effect's EffectSpec, by name (in name order)."""
    return {m.EFFECT.name: m.EFFECT for m in _modules()}


def declared_parameters() -> tuple:
    """The ParameterSpecs the effects declare as new solver parameters (effect order)."""
    out, seen = [], set()
    for m in _modules():
        for spec in m.EFFECT.parameters:
            if spec.declared:
                if spec.field in seen:  # pragma: no cover - a packaging mistake
                    raise RuntimeError(f"solver parameter {spec.field} is declared by two effects")
                seen.add(spec.field)
                out.append(spec)
    return tuple(out)


def registered() -> list:
    """The ``apply`` of every effect that has a mechanism of its own, in name order (a lower
    ``APPLY_ORDER`` first: an effect that moves what others build on, such as the fruit's centre),
    each called only when its parameters are not all at their off values (off: the system is left as built,
    so the base model stays bit for bit)."""
    return [_when_on(m) for m in _modules() if hasattr(m, "apply")]


def _when_on(module):
    def apply(sysm, p, case=None):
        return sysm if is_off(module.EFFECT, p) else module.apply(sysm, p, case)
    apply.__name__ = apply.__qualname__ = f"{module.EFFECT.name}.apply"
    return apply


def is_off(spec: EffectSpec, p) -> bool:
    """Whether every parameter of ``spec`` is at its off value in ``p``."""
    return all(getattr(p, q.field) == q.off for q in spec.parameters)


def with_values(name: str, values, params=None):
    """``params`` (default: the defaults) with effect ``name``'s parameters set to ``values`` (one
    per parameter, in EffectSpec order), through load_params' checks -- the same call as the
    calibration candidates' ``apply(name, values, params)``. Raises SolverInputError in one line
    for an unknown effect, a wrong count, or a value outside its bounds."""
    from ..interface import SolverInputError

    effects = registry()
    if name not in effects:
        raise SolverInputError(f"unknown effect {name!r} (known: {', '.join(effects)})")
    return set_values(effects[name], values, params)


def set_values(spec: EffectSpec, values, params=None):
    """``params`` (default: the defaults) with ``spec``'s parameters set to ``values``, each checked
    against its bounds, then through load_params' checks, so an effect never builds parameters the
    solver refuses."""
    import dataclasses

    from ..interface import SolverInputError
    from ..params import load_params

    values = tuple(values)
    if len(values) != len(spec.parameters):
        raise SolverInputError(f"effect {spec.name} takes {len(spec.parameters)} value(s), got {len(values)}")
    changes = {}
    for q, v in zip(spec.parameters, values):
        v = float(v)
        if not q.low <= v <= q.high or (q.choices and v not in q.choices):
            raise SolverInputError(f"effect {spec.name}: {q.field} = {v:g} is outside its bounds [{q.low:g}, {q.high:g}]")
        changes[q.field] = v
    base = params if params is not None else load_params()
    return load_params({**dataclasses.asdict(base), **changes})
