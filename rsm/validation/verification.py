"""Verification of the solver as a mechanics reviewer reads it, as plain data: how the responses
move with the mesh (the three fidelities) and with the step (``step_scale`` 1, 1/2, 1/4), the
energy balance of every run, and the analytic single-point checks of the section.

The same checks are tests (tests/test_solver_physics.py, tests/test_solver_beam.py); this module
puts their numbers in the validation report, for the parameters the validation was run with.
"""
from __future__ import annotations

import dataclasses
import math

from solver import LoadCase, simulate
from solver.interface import FIDELITIES

# pure pulls across the angle range and one combined pull and twist (the centre of Table 6's twist)
CASES = ((0.0, 5.0, 0.0), (60.0, 5.0, 0.0), (90.0, 5.0, 0.0), (45.0, 5.0, 1.57))
STEP_SCALES = (1.0, 0.5, 0.25)
BALANCE_TOL = 0.01       # energy balance error within 1% of the external work (tests/test_solver_physics.py)
AXIAL_TOL = 0.02         # elastic-stalk pull peak within 2% of the layer's normal strength x the stalk's area
ELASTIC_STALK = {"stalk_yield_stress_MPa": 1000.0, "stalk_failure_stress_MPa": 1000.0}


def count_runs() -> int:
    """How many solves ``run_verification`` makes (for a progress bar)."""
    return len(CASES) * len(FIDELITIES) * len(STEP_SCALES) + 2


def relative_change(value, reference):
    """|value - reference| / |reference|, or None when either is missing or the reference is 0."""
    if value is None or reference is None or reference == 0:
        return None
    return abs(value - reference) / abs(reference)


def _row(case, fidelity, step_scale, res) -> dict:
    external = res.energies_Nmm.get("external")
    error = res.info.get("energy_balance_error_Nmm")
    return {"angle_deg": case[0], "pull_mm_s": case[1], "twist_rad_s": case[2], "fidelity": fidelity,
            "step_scale": step_scale, "status": res.status, "force_N": res.force_N, "time_s": res.time_s,
            "specimen_displacement_at_peak_mm": res.info.get("specimen_displacement_at_peak_mm"),
            "external_work_Nmm": external, "energy_balance_error_Nmm": error,
            "relative_balance_error": (abs(error) / abs(external) if error is not None and external else None),
            "steps": res.info.get("steps")}


def convergence_summary(rows: list[dict]) -> list[dict]:
    """Per case and fidelity: how far the step's halvings move force and time (s = 1 against the
    finest step, 1/4), how far the mesh is from ``fine`` (at the finest step), and the largest
    relative energy balance error over the step scales."""
    by = {(r["angle_deg"], r["pull_mm_s"], r["twist_rad_s"], r["fidelity"], r["step_scale"]): r for r in rows}
    finest, coarsest = min(STEP_SCALES), max(STEP_SCALES)
    out = []
    for case in dict.fromkeys((r["angle_deg"], r["pull_mm_s"], r["twist_rad_s"]) for r in rows):
        best_mesh = by.get((*case, FIDELITIES[-1], finest))
        for fidelity in FIDELITIES:
            ref, first = by.get((*case, fidelity, finest)), by.get((*case, fidelity, coarsest))
            if ref is None or first is None:
                continue
            balances = [by[(*case, fidelity, s)]["relative_balance_error"] for s in STEP_SCALES
                        if (*case, fidelity, s) in by]
            balances = [b for b in balances if b is not None]
            out.append({"angle_deg": case[0], "pull_mm_s": case[1], "twist_rad_s": case[2], "fidelity": fidelity,
                        "force_N": first["force_N"], "time_s": first["time_s"],
                        "step_change_force": relative_change(first["force_N"], ref["force_N"]),
                        "step_change_time": relative_change(first["time_s"], ref["time_s"]),
                        # None at the finest mesh itself: it is the reference
                        "mesh_change_force": None if ref is best_mesh else
                        relative_change(ref["force_N"], best_mesh and best_mesh["force_N"]),
                        "mesh_change_time": None if ref is best_mesh else
                        relative_change(ref["time_s"], best_mesh and best_mesh["time_s"]),
                        "max_relative_balance_error": max(balances) if balances else None})
    return out


def analytic_checks(params, fidelity: str, solve=simulate) -> list[dict]:
    """Single-point checks with the stalk kept elastic: a pure pull peaks at the layer's normal
    strength times the stalk's section (within 2%), a pure twist's peak torque lies between first
    yield of the layer's shear (tau J / r) and its fully developed shear ((2 pi / 3) r^3 tau), and a
    twist alone passes (almost) no force."""
    p = dataclasses.replace(params, **ELASTIC_STALK)
    r = 0.5 * p.stalk_diameter_mm
    pull = solve(LoadCase(0.0, 5.0, 0.0), p, fidelity)
    target = p.layer_normal_strength_MPa * math.pi * r ** 2
    twist = solve(LoadCase(0.0, 0.0, 1.0), p, fidelity)
    tau = p.layer_shear_strength_MPa
    first, full = tau * (math.pi * r ** 4 / 2) / r, 2 * math.pi / 3 * r ** 3 * tau
    torque = twist.info.get("peak_torque_Nmm") if twist.status == "ok" else None
    change = relative_change(pull.force_N if pull.status == "ok" else None, target)
    return [
        {"check": "pure pull at 0 deg, elastic stalk: peak force = layer normal strength x stalk section",
         "ours": pull.force_N, "low": target * (1 - AXIAL_TOL), "high": target * (1 + AXIAL_TOL), "unit": "N",
         "pass": change is not None and change <= AXIAL_TOL},
        {"check": "pure twist, elastic stalk: peak torque between tau J / r and (2 pi / 3) r^3 tau",
         "ours": torque, "low": first, "high": full, "unit": "N mm",
         "pass": torque is not None and first <= torque <= full},
        {"check": "pure twist, elastic stalk: force through the layer below 1% of strength x section",
         "ours": twist.force_N, "low": 0.0, "high": 0.01 * tau * math.pi * r ** 2, "unit": "N",
         "pass": twist.force_N is not None and twist.force_N < 0.01 * tau * math.pi * r ** 2},
    ]


def run_verification(params, fidelity: str = "default", progress=None, solve=simulate) -> dict:
    """Every case of CASES at every fidelity and step scale (a multiple of the parameters' own
    ``step_scale``), their convergence summary, and the analytic checks at ``fidelity``;
    ``progress()`` is called after each solve."""
    rows = []
    for case in CASES:
        for fid in FIDELITIES:
            for s in STEP_SCALES:
                p = params if s == 1.0 else dataclasses.replace(params, step_scale=s * params.step_scale)
                rows.append(_row(case, fid, s, solve(LoadCase(*case), p, fid)))
                if progress:
                    progress()
    checks = analytic_checks(params, fidelity, solve)
    for _ in range(2):
        if progress:
            progress()
    worst = max((r["relative_balance_error"] for r in rows if r["relative_balance_error"] is not None), default=None)
    checks.append({"check": f"energy balance of the {len(rows)} runs above: error within "
                            f"{BALANCE_TOL:.0%} of the external work", "ours": worst, "low": 0.0,
                   "high": BALANCE_TOL, "unit": "of the work", "pass": worst is not None and worst <= BALANCE_TOL})
    return {"cases": [list(c) for c in CASES], "step_scales": list(STEP_SCALES), "fidelities": list(FIDELITIES),
            "runs": rows, "summary": convergence_summary(rows), "analytic": checks}
