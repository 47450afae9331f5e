"""Distributions a population file may declare: a small registry, one module per kind.

Each module defines ``NAME`` (the ``dist = "..."`` of the TOML), ``FIELDS`` (its required keys)
and ``make(spec, where) -> Distribution``, checking its numbers (one-line ``RsmInputError``
naming ``where``). A ``Distribution`` turns uniforms ``u`` in (0, 1) into draws by its inverse
CDF, ``ppf(u, drawn)``, so a stream of draws is stable under a longer sample (the first N
apples of N + k are the same) and every kind is sampled the same way. ``drawn`` holds the
parameters drawn before it (only ``scaled`` uses it; ``needs`` names what it reads).
A ppf uses exact arithmetic, ``scipy.special`` and ``with_libm``, never numpy's ``exp``/``log``
ufuncs, so a seed draws the same apples on every x86-64 machine (see ``with_libm``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ...errors import RsmInputError
from ...format import brief, is_finite_number
from ...registry import discover, is_text, need

# keys any parameter table may carry for people reading the file
COMMENT_KEYS = ("source", "note")


@dataclass(frozen=True)
class Distribution:
    kind: str
    args: tuple                                   # (name, value) pairs, as declared
    ppf: Callable                                 # (u: ndarray, drawn: dict) -> ndarray
    mean: float | None = None                     # of the draws, when known in closed form
    sd: float | None = None
    needs: tuple = ()                             # names of parameters it reads from drawn


_NEEDS = (need("NAME", is_text, "NAME (the dist of the TOML, text)"),
          need("FIELDS", lambda v: isinstance(v, tuple), "FIELDS (a tuple of its required keys)"),
          need("make", callable, "make(spec, where) -> Distribution"))


def _modules() -> dict:
    """Every kind module by NAME; one lacking NAME, FIELDS or make is refused in one line naming its file."""
    import sys

    return {m.NAME: m for m in discover(sys.modules[__name__], "distribution kind", _NEEDS, key="NAME")}


def with_libm(func: Callable, values) -> np.ndarray:
    """``func``, a scalar function of Python's ``math`` (the C library), applied to each value.

    Why not numpy's ufunc: numpy evaluates float64 ``exp`` and ``log`` through its own AVX-512
    kernels on CPUs that have them and through the C library elsewhere, and the two differ in the
    last bit, so the same seed would draw different apples on different machines (and a solver
    step decision can turn on that bit). A population is a few thousand draws, so the loop costs
    nothing that matters."""
    values = np.asarray(values, float)
    return np.fromiter(map(func, values.ravel().tolist()), float, count=values.size).reshape(values.shape)


def number(spec: dict, key: str, where: str) -> float:
    value = spec.get(key)
    if not is_finite_number(value):   # TOML integers are unbounded: 10**400 is no float
        raise RsmInputError(f"{where}: {key} = {brief(value)} is not a finite number")
    return float(value)


def positive(spec: dict, key: str, where: str) -> float:
    value = number(spec, key, where)
    if not value > 0:
        raise RsmInputError(f"{where}: {key} = {value:g} must be positive")
    return value


def make(spec: dict, where: str) -> Distribution:
    """The distribution a parameter table declares (``dist`` plus that kind's fields)."""
    if not isinstance(spec, dict):
        raise RsmInputError(f"{where} must be a table with dist = one of {', '.join(sorted(KINDS))}")
    kind = spec.get("dist")
    if not isinstance(kind, str) or kind not in KINDS:   # a list or table is not hashable: test the type first
        raise RsmInputError(f"{where}: unknown distribution {kind!r} (known: {', '.join(sorted(KINDS))})")
    module = KINDS[kind]
    allowed = set(module.FIELDS) | set(getattr(module, "OPTIONAL", ())) | {"dist", *COMMENT_KEYS}
    extra = sorted(set(spec) - allowed)
    if extra:
        raise RsmInputError(f"{where}: {kind} takes {', '.join(module.FIELDS)}, not {extra[0]!r}")
    missing = [k for k in module.FIELDS if k not in spec]
    if missing:
        raise RsmInputError(f"{where}: {kind} needs {missing[0]}")
    return module.make(spec, where)


KINDS = _modules()   # last: the kind modules import the helpers above
