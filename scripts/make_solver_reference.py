"""Record the answers of the solver before issue 12 for the paper's 36 Table 6 runs as a reference JSON.

``tests/test_solver_reference.py`` compares every later solver against it. The recording runs
commit d34ceb3's solver (the pure numpy one, before the kernels were rewritten), checked out as a
git worktree (benchmarks/baseline_tree.py) and run in a subprocess with the same interpreter, on
this machine. Records status, force_N, time_s, energies and the info entries (except wall time)
of each run at ``coarse`` and ``default``, and of three runs at ``fine``, and which machine wrote
them: that solver rounds as its machine's BLAS kernels and SIMD paths do (its answers on two
machines differ by up to 1.6e-9 in force and time on the same step sequence,
reports/solver_reference_reproducibility.md), while the rewrite's are the same on every machine.

Usage: python scripts/make_solver_reference.py [-o tests/data/solver_reference.json] [--force]
Refuses to overwrite an existing file unless --force is given (it is the committed reference).
"""
from __future__ import annotations

import argparse
import datetime
import json
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from baseline_tree import BASELINE_COMMIT, baseline_worktree, machine_description, solve_cases  # noqa: E402

FINE_ORDERS = (1, 20, 21)  # Table 6 run numbers also solved at fine: axial pull, oblique twist, oblique pull + twist

def table6_cases() -> list[dict]:
    """The 36 Table 6 runs at coarse and default fidelity, and FINE_ORDERS also at fine."""
    sys.path.insert(0, str(ROOT))
    from rsm.reference import read_table
    cases = []
    for row in read_table("table6_runs.csv").itertuples():
        inputs = {"angle_deg": float(row.angle_deg), "pull_mm_s": float(row.pull_mm_s),
                  "twist_rad_s": float(row.twist_rad_s)}
        for fid in ("coarse", "default") + (("fine",) if int(row.order) in FINE_ORDERS else ()):
            cases.append({"order": int(row.order), "inputs": inputs, "fidelity": fid})
    return cases


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--output", default=str(ROOT / "tests" / "data" / "solver_reference.json"))
    ap.add_argument("--force", action="store_true", help="overwrite an existing reference")
    args = ap.parse_args(argv)
    out = Path(args.output)
    if out.exists() and not args.force:
        print(f"{out} exists (the committed reference); use --force to overwrite", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp, baseline_worktree(Path(tmp)) as tree:
        got = solve_cases(tree, table6_cases())
    runs = got["runs"]
    data = {"about": "answers of the solver before issue 12's rewrite; see scripts/make_solver_reference.py",
            "solver_version": got["solver_version"], "commit": BASELINE_COMMIT, "machine": machine_description(),
            "written": datetime.date.today().isoformat(), "runs": runs}
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(data, indent=1, allow_nan=False) + "\n")
    print(f"wrote {out} ({len(runs)} runs, {BASELINE_COMMIT}'s solver on {data['machine']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
