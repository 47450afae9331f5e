"""Acceptance 1 of issue 12: the compiled solver gives the answers of the solver before it.

tests/data/solver_reference.json holds the outputs of the previous (pure numpy) solver, written
once by scripts/make_solver_reference.py at commit d34ceb3: the 36 Table 6 runs at coarse and
default fidelity and three of them at fine.

The compiled kernels equal the numpy forms to ~1e-15 (test_solver_kernels), but not bit for bit,
and the residual's round-off at convergence is ~10% of the Newton tolerance (newton_tol = 1e-8 of
the layer's strength force), so a round-off difference can flip a decision inside Newton
(tangent reuse, line search) or of the step control. Hence:

- same step sequence (equal step, rejected-step and Newton-iteration counts): force_N and time_s
  agree to SAME_PATH_RTOL = newton_tol = 1e-8 relative (measured: <= 1.5e-10 at default, <= 2.0e-9
  at coarse), energies and the other info values to 1e-6 of their scale (measured <= 5.3e-8 of the
  external work at coarse, 4.6e-7 in run 33 at default: energies sum ~100-280 steps, each
  converged to newton_tol, and the elastic energy left after the snap-back is the most sensitive);
- a flipped step sequence: force_N and time_s agree to 0.5% (measured <= 0.12%, run 13 at coarse, in
  reports/solver_reference_reproducibility.md), well inside the step-halving sensitivity of 3%
  (test_solver_physics); energies are not compared (the energy left after the snap-back depends on
  where the steps fall). One run exceeds 0.5% and is listed in BEYOND_HALF_PERCENT with its measured
  difference: run 1 (axial pull at 10 mm/s) at coarse, where the step just before the peak needs 3
  Newton iterations instead of the reference's 4 (the iterates differ from the first solve of a step
  restarted from a 9e10-tolerance residual after a failed step), so the next step grows from 0.01 to
  0.015 s and the coarse sampling of the viscous peak gives 24.33 N at 0.5934 s against 24.19 N at
  0.5891 s (0.59%, 0.72%); at default the same run agrees to 3e-15. The reference's own code
  (d34ceb3) takes the same 29-step path on an AMD EPYC (AVX2) machine: the reference is one
  machine's rounding, and scripts/reference_reproducibility.py measures how well its writer
  reproduces it elsewhere.

In pure torsion the resultant force is round-off (~1e-12 N): forces are compared to 1e-8 of the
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
SAME_PATH_RTOL = 1e-8      # the Newton tolerance (solver/params.toml newton_tol)
SAME_PATH_OTHER = 1e-6     # energies (of the external work) and the other info values
FLIPPED_RTOL = 5e-3
_P = load_params()
FORCE_SCALE_N = _P.layer_normal_strength_MPa * math.pi * (0.5 * _P.stalk_diameter_mm) ** 2   # Newton's force unit
# runs beyond the 0.5% of issue 12 (see above): (order, fidelity) -> measured relative difference
# of force_N and time_s, asserted not to grow
BEYOND_HALF_PERCENT = {(1, "coarse"): 0.0075}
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
    rtol = SAME_PATH_RTOL if same else BEYOND_HALF_PERCENT.get((ref["order"], ref["fidelity"]), FLIPPED_RTOL)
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
