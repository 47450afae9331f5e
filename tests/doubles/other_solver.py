"""A solver double that shares nothing with this project's solver but the contract of
``rsm.runs.solvers``: other input names (a chemical reactor's temperature and pressure), one output
of another name, no ``INPUT_TYPE`` (it is called with a dict) and a mapping as its result.
``yield_pct`` is a closed form, so a test can check every number ``rsm run`` writes."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

SOLVER_VERSION = "other-1"
INPUT_NAMES = ("temperature_C", "pressure_kPa")
OUTPUT_NAMES = ("yield_pct",)


@dataclass(frozen=True)
class ReactorParams:
    best_temperature_C: float = 80.0
    best_pressure_kPa: float = 200.0


def load_params(overrides: dict | None = None) -> ReactorParams:
    return dataclasses.replace(ReactorParams(), **dict(overrides or {}))


def yield_pct(temperature_C: float, pressure_kPa: float, params: ReactorParams) -> float:
    return 90.0 - 0.01 * (temperature_C - params.best_temperature_C) ** 2 \
        - 1e-4 * (pressure_kPa - params.best_pressure_kPa) ** 2


def solve(inputs: dict, params: ReactorParams | None = None, fidelity: str = "default") -> dict:
    params = params or load_params()
    if inputs["pressure_kPa"] == 0:
        return {"status": "no_load", "reason": "no pressure: no reaction"}
    return {"status": "ok", "reason": "", "yield_pct": yield_pct(inputs["temperature_C"], inputs["pressure_kPa"], params)}
