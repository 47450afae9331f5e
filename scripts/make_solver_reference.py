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
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from baseline_tree import BASELINE_COMMIT, baseline_worktree, machine_description  # noqa: E402

FINE_ORDERS = (1, 20, 21)  # Table 6 run numbers also solved at fine: axial pull, oblique twist, oblique pull + twist

# run inside the worktree: imports that commit's solver and table reader
_RECORD = r'''
import json, sys
from rsm.reference import read_table
from solver import SOLVER_VERSION, LoadCase, load_params, simulate
fine_orders = set(json.loads(sys.argv[1]))
p = load_params()
runs = []
for row in read_table("table6_runs.csv").itertuples():
    case = LoadCase(float(row.angle_deg), float(row.pull_mm_s), float(row.twist_rad_s))
    for fid in ("coarse", "default") + (("fine",) if int(row.order) in fine_orders else ()):
        res = simulate(case, p, fid)
        print(f"run {row.order:2d} {fid:7s} {res.status} F={res.force_N} t={res.time_s}", file=sys.stderr, flush=True)
        runs.append({"order": int(row.order),
                     "inputs": {"angle_deg": case.angle_deg, "pull_mm_s": case.pull_mm_s, "twist_rad_s": case.twist_rad_s},
                     "fidelity": fid, "status": res.status, "reason": res.reason, "force_N": res.force_N,
                     "time_s": res.time_s, "energies_Nmm": res.energies_Nmm,
                     "info": {k: v for k, v in res.info.items() if k != "wall_s"}})
json.dump({"solver_version": SOLVER_VERSION, "runs": runs}, sys.stdout)
'''


def record(tree: Path) -> dict:
    """The runs, as solved by the solver of the worktree ``tree``."""
    done = subprocess.run([sys.executable, "-c", _RECORD, json.dumps(FINE_ORDERS)], cwd=tree,
                          env={**os.environ, "PYTHONPATH": str(tree)}, stdout=subprocess.PIPE, text=True, check=True)
    return json.loads(done.stdout)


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
        got = record(tree)
    data = {"about": "answers of the solver before issue 12's rewrite; see scripts/make_solver_reference.py",
            "solver_version": got["solver_version"], "commit": BASELINE_COMMIT, "machine": machine_description(),
            "written": datetime.date.today().isoformat(), "runs": got["runs"]}
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(data, indent=1, allow_nan=False) + "\n")
    print(f"wrote {out} ({len(got['runs'])} runs, {BASELINE_COMMIT}'s solver on {data['machine']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
