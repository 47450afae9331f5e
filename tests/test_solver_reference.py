"""Acceptance 1 of issue 12: the compiled solver gives the answers of the solver before it.

tests/data/solver_reference.json holds the outputs of the previous (pure numpy) solver, written
once by scripts/make_solver_reference.py at commit d34ceb3: the 36 Table 6 runs at coarse and
default fidelity and three of them at fine. Where a run takes the same steps and Newton
iterations, every response agrees to 1e-9 relative; where a round-off difference flips an
adaptive step decision (different step or iteration counts), force_N and time_s still agree to
0.5%, well inside the step-halving sensitivity of 3% (test_solver_physics).
"""
import json
import math
from pathlib import Path

import pytest

from solver import LoadCase, load_params, simulate

REFERENCE = json.loads((Path(__file__).parent / "data" / "solver_reference.json").read_text())
RUNS = REFERENCE["runs"]
COUNTS = ("steps", "rejected_steps", "newton_iterations")
SAME_PATH_RTOL = 1e-9
FLIPPED_RTOL = 5e-3
# a fast subset, run on every `make test-fast`: axial pull, torsion, oblique pull and twist
FAST = {(1, "coarse"), (2, "coarse"), (21, "coarse"), (33, "coarse"), (21, "default")}


def _close(a, b, rtol, scale=0.0):
    if a is None or b is None:
        return a is b
    return abs(a - b) <= rtol * max(abs(b), scale, 1e-300)


def compare(ref: dict) -> tuple[bool, list[str]]:
    """(same step sequence?, list of disagreements beyond the tolerance that applies)."""
    res = simulate(LoadCase(**ref["inputs"]), load_params(), ref["fidelity"])
    bad = []
    if res.status != ref["status"]:
        return False, [f"status {res.status} != {ref['status']} ({res.reason})"]
    same = all(res.info.get(k) == ref["info"].get(k) for k in COUNTS)
    if not same:
        for key in ("force_N", "time_s"):
            if not _close(getattr(res, key), ref[key], FLIPPED_RTOL):
                bad.append(f"{key} {getattr(res, key)!r} vs {ref[key]!r} (steps flipped, > 0.5%)")
        return False, bad
    for key in ("force_N", "time_s"):
        if not _close(getattr(res, key), ref[key], SAME_PATH_RTOL):
            bad.append(f"{key} {getattr(res, key)!r} vs {ref[key]!r}")
    scale = abs(ref["energies_Nmm"]["external"])
    for key, value in ref["energies_Nmm"].items():
        if not _close(res.energies_Nmm[key], value, SAME_PATH_RTOL, scale):
            bad.append(f"energy {key} {res.energies_Nmm[key]!r} vs {value!r}")
    for key, value in ref["info"].items():
        got = res.info.get(key)
        if isinstance(value, str) or key in COUNTS:
            if got != value:
                bad.append(f"info {key} {got!r} vs {value!r}")
        elif key == "energy_balance_error_Nmm":
            if not _close(got, value, SAME_PATH_RTOL, scale):
                bad.append(f"info {key} {got!r} vs {value!r}")
        elif not (isinstance(got, (int, float)) and math.isfinite(got) and _close(got, value, SAME_PATH_RTOL, 1e-12)):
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
