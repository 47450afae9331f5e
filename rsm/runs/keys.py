"""Run keys: a run is identified by what determines its result, hashed.

The key is the sha256 of canonical JSON (sorted keys, no whitespace, floats in Python's
shortest round-trip form) of the load-case inputs, the full solver parameters, the fidelity,
the solver's identity and its version. Identical campaigns therefore share keys and a changed
parameter, fidelity or solver version does not.
"""
from __future__ import annotations

import hashlib
import json
import math


def canonical_json(obj) -> str:
    """Deterministic JSON text of plain data (dict, list, str, int, float, bool, None)."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False, ensure_ascii=True)


def sha256_text(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def canonical_inputs(values: dict, names=None) -> dict:
    """Solver inputs (``names``, default all of ``values``) as floats; ``10`` and ``10.0`` (and
    ``-0.0`` and ``0.0``) agree. The key's JSON sorts the names, so their order does not matter."""
    out = {}
    for name in (tuple(values) if names is None else names):
        value = float(values[name])
        if not math.isfinite(value):
            raise ValueError(f"{name} = {value!r} is not finite")
        out[name] = value + 0.0  # turns -0.0 into 0.0
    return out


def run_key(inputs: dict, params: dict, fidelity: str, solver: str, solver_version: str) -> str:
    """The store key of one run: 64 hex digits."""
    payload = {
        "inputs": canonical_inputs(inputs),
        "params": params,
        "fidelity": fidelity,
        "solver": solver,
        "solver_version": solver_version,
    }
    return sha256_text(canonical_json(payload))
