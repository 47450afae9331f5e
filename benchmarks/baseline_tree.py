"""The solver before issue 12 (commit ``BASELINE_COMMIT``, numpy only), checked out as a git worktree:
where the solver bench, scripts/make_solver_reference.py and scripts/reference_reproducibility.py run the previous implementation from."""
from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BASELINE_COMMIT = "d34ceb3"


@contextmanager
def baseline_worktree(parent: Path, commit: str = BASELINE_COMMIT):
    """Yield ``parent/baseline``, a detached worktree of ``commit``; removed (and pruned) on exit."""
    tree = Path(parent) / "baseline"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), commit],
                   check=True, capture_output=True)
    try:
        yield tree
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], capture_output=True)
        subprocess.run(["git", "-C", str(ROOT), "worktree", "prune"], capture_output=True)


# run with PYTHONPATH at a tree: that tree's solver answers each case read from stdin
_SOLVE = r'''
import json, sys
from solver import SOLVER_VERSION, LoadCase, load_params, simulate
p = load_params()
out = []
for case in json.load(sys.stdin):
    res = simulate(LoadCase(**case["inputs"]), p, case["fidelity"])
    print(f"run {case['order']:2d} {case['fidelity']:7s} {res.status} F={res.force_N} t={res.time_s}",
          file=sys.stderr, flush=True)
    out.append({**case, "status": res.status, "reason": res.reason, "force_N": res.force_N, "time_s": res.time_s,
                "energies_Nmm": res.energies_Nmm, "info": {k: v for k, v in res.info.items() if k != "wall_s"}})
json.dump({"solver_version": SOLVER_VERSION, "runs": out}, sys.stdout)
'''


def solve_cases(tree: Path, cases: list[dict]) -> dict:
    """Each case ({"order", "inputs", "fidelity"}) solved by the solver of ``tree`` (a worktree, or
    this checkout) in a subprocess with this interpreter: {"solver_version", "runs"}, each run the
    case with status, reason, force_N, time_s, energies_Nmm and info (without wall time) added.
    Progress goes to stderr."""
    done = subprocess.run([sys.executable, "-c", _SOLVE], input=json.dumps(cases), cwd=tree,
                          env={**os.environ, "PYTHONPATH": str(tree)}, stdout=subprocess.PIPE, text=True, check=True)
    return json.loads(done.stdout)


def machine_description() -> str:
    """CPU model, numpy version with the widest vector unit its SIMD dispatch uses, Python version."""
    model = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numpy as np
    from numpy._core._multiarray_umath import __cpu_features__ as features  # numpy's SIMD dispatch
    vector = next((f for f in ("AVX512F", "AVX2", "AVX", "SSE42") if features.get(f)), "unknown")
    return (f"{model or platform.processor() or platform.machine()}, numpy {np.__version__} "
            f"(widest vector unit {vector}), Python {platform.python_version()}")
