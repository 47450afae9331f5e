"""Physics effects: the extension point of the solver (issue 13 adds them, one module each).

An effect is one module in this package with

    NAME = "grip_spring"                     # short, unique
    def apply(sysm: System, p: SolverParams) -> System: ...

``structure.build`` calls every registered effect's ``apply`` in name order after the model's
own groups are built; an effect whose parameters leave it off returns ``sysm`` unchanged, so
with default parameters the answers stay those of the base model. ``apply`` may

- add element groups (solver.elements.ElementGroup) and nodes: ``sysm.with_elements(group,
  x0=...)``; each group's ``stored_energy`` and ``dissipation`` feed the energy ledger (a new
  dissipation name becomes a new entry of ``RunResult.energies_Nmm`` and enters the balance);
- change the geometry or the existing groups (``dataclasses.replace`` on the frozen data), e.g.
  a stalk eccentric to the twist axis, a longer branch, a layer area unlike the stalk's section.

An effect's parameters are fields of solver.SolverParams with their defaults in params.toml
(which switch it off), so `rsm solve --param` and campaigns see them like any other.
"""
from __future__ import annotations

import importlib
import pkgutil
from functools import lru_cache


@lru_cache(maxsize=1)
def _modules() -> tuple:
    mods = [importlib.import_module(f"{__name__}.{m.name}") for m in pkgutil.iter_modules(__path__)
            if not m.name.startswith("_")]
    return tuple(sorted(mods, key=lambda m: m.NAME))


def registered() -> list:
    """The ``apply`` functions of every effect module in this package, in NAME order."""
    return [m.apply for m in _modules()]
