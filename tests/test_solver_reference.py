"""Acceptance 1 of issue 12: the compiled solver gives the answers of the solver before it.

tests/data/solver_reference.json holds the outputs of the previous (pure numpy) solver, commit
d34ceb3, written by scripts/make_solver_reference.py (which runs that commit from a git worktree)
on an AMD EPYC (AVX2) machine: the 36 Table 6 runs at coarse and default fidelity and three of them
at fine. The reference first committed (tests/data/solver_reference_first_machine.json) was written
by the same code on another machine; that code does not reproduce it here to 1e-9 (up to 1.6e-9 on
the same step sequence, 0.59% / 0.72% on a flipped one, reports/solver_reference_reproducibility.md),
because the numpy solver rounds as its machine's BLAS kernels and SIMD paths do. The compiled
solver does not depend on them (test_solver_machine_independence), so its comparison with a
reference written on one machine is the same on every machine.

The compiled kernels equal the numpy forms to ~1e-15 (test_solver_kernels), but not bit for bit,
and the residual's round-off at convergence is ~10% of the Newton tolerance (newton_tol = 1e-8 of
the layer's strength force), so a round-off difference can flip a decision inside Newton
(tangent reuse, line search) or of the step control. Hence:

- same step sequence (equal step, rejected-step and Newton-iteration counts): force_N and time_s
  agree to issue 12's 1e-9 relative (measured: <= 9.3e-11 force, 1.5e-10 time); the counts are
  equal; the energies and the other info values agree to SAME_PATH_OTHER = 1e-7 of their scale
  (the external work for energies; measured <= 1.05e-8 of it, run 22 at default, 3e-8 of the
  elastic and viscous energies themselves). Energies are not held to 1e-9: they depend on the
  internal state after the snap-back, which the Newton tolerance fixes far less tightly than the
  reaction force (run 25 at default solved with newton_tol 1e-9 instead of 1e-8 keeps its 94 steps
  and its force to 6e-12, and moves its elastic and viscous energies by 2.5% and 2.8%);
- a flipped step sequence: force_N and time_s agree to 0.5% (measured <= 0.12%, run 13 at coarse),
  well inside the step-halving sensitivity of 3% (test_solver_physics); energies are not compared
  (the energy left after the snap-back depends on where the steps fall).

In pure torsion the resultant force is round-off (~1e-12 N): forces are compared to 1e-9 of the
layer's strength force, and the time and travel at that "peak" are not compared; likewise the
torque of a pure pull is compared to 1e-7 of that force times 1 mm.
"""
import json
import math
from pathlib import Path

import pytest

from solver import LoadCase, load_params, simulate

REFERENCE = json.loads((Path(__file__).parent / "data" / "solver_reference.json").read_text())
RUNS = REFERENCE["runs"]
COUNTS = ("steps", "rejected_steps", "newton_iterations")
SAME_PATH_RTOL = 1e-9      # force_N and time_s on the same step sequence (issue 12)
SAME_PATH_OTHER = 1e-7     # energies (of the external work) and the other info values
FLIPPED_RTOL = 5e-3
_P = load_params()
FORCE_SCALE_N = _P.layer_normal_strength_MPa * math.pi * (0.5 * _P.stalk_diameter_mm) ** 2   # Newton's force unit
AT_PEAK = ("t_peak_s", "displacement_at_peak_mm", "specimen_displacement_at_peak_mm")
# a fast subset, run on every `make test-fast`: axial pull, torsion, oblique pull and twist
FAST = {(1, "coarse"), (2, "coarse"), (21, "coarse"), (33, "coarse"), (21, "default")}


def _close(a, b, rtol, scale=0.0):
    if a is None or b is None:
        return a is b
    return abs(a - b) <= rtol * max(abs(b), scale, 1e-300)


def _info_scale(key, external):
    if key == "energy_balance_error_Nmm":
        return external
    if key == "peak_torque_Nmm":     # round-off (~1e-11 N mm) in a pure pull
        return FORCE_SCALE_N * 1.0
    return 1e-6


def compare(ref: dict) -> tuple[bool, list[str]]:
    """(same step sequence?, list of disagreements beyond the tolerance that applies)."""
    res = simulate(LoadCase(**ref["inputs"]), load_params(), ref["fidelity"])
    bad = []
    if res.status != ref["status"]:
        return False, [f"status {res.status} != {ref['status']} ({res.reason})"]
    same = all(res.info.get(k) == ref["info"].get(k) for k in COUNTS)
    scales = {"force_N": FORCE_SCALE_N, "time_s": 0.0}
    rtol = SAME_PATH_RTOL if same else FLIPPED_RTOL
    for key in ("force_N", "time_s"):
        if not _close(getattr(res, key), ref[key], rtol, scales[key] if same else 0.0):
            bad.append(f"{key} {getattr(res, key)!r} vs {ref[key]!r}" + ("" if same else f" (steps flipped, > {rtol:.2%})"))
    if not same:
        return False, bad
    scale = abs(ref["energies_Nmm"]["external"])
    for key, value in ref["energies_Nmm"].items():
        if not _close(res.energies_Nmm[key], value, SAME_PATH_OTHER, scale):
            bad.append(f"energy {key} {res.energies_Nmm[key]!r} vs {value!r}")
    no_peak = ref["force_N"] is not None and ref["force_N"] < SAME_PATH_RTOL * FORCE_SCALE_N
    for key, value in ref["info"].items():
        got = res.info.get(key)
        if isinstance(value, str) or key in COUNTS or isinstance(value, int):
            if got != value:
                bad.append(f"info {key} {got!r} vs {value!r}")
        elif no_peak and key in AT_PEAK:
            continue
        elif not (isinstance(got, (int, float)) and math.isfinite(got)
                  and _close(got, value, SAME_PATH_OTHER, _info_scale(key, scale))):
            bad.append(f"info {key} {got!r} vs {value!r}")
    return True, bad


def _id(ref):
    return f"run{ref['order']}-{ref['fidelity']}"


@pytest.mark.parametrize("ref", [r for r in RUNS if (r["order"], r["fidelity"]) in FAST], ids=_id)
def test_a_subset_of_table6_runs_gives_the_reference_answers(ref):
    _, bad = compare(ref)
    assert not bad, bad


@pytest.mark.slow
@pytest.mark.parametrize("ref", [r for r in RUNS if (r["order"], r["fidelity"]) not in FAST], ids=_id)
def test_every_table6_run_gives_the_reference_answers(ref):
    _, bad = compare(ref)
    assert not bad, bad


def test_the_reference_covers_36_runs_at_coarse_and_default_and_3_at_fine():
    by_fid = {f: sorted(r["order"] for r in RUNS if r["fidelity"] == f) for f in ("coarse", "default", "fine")}
    assert by_fid["coarse"] == by_fid["default"] == list(range(1, 37))
    assert len(by_fid["fine"]) == 3
