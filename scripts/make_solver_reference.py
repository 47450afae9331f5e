"""Record the solver's answers for the paper's 36 Table 6 runs as a reference JSON.

Written once, before the solver's kernels were rewritten (issue 12), from commit d34ceb3's
solver: ``tests/test_solver_reference.py`` compares every later solver against it. Records
status, force_N, time_s, energies and the info entries (except wall time) of each run at
``coarse`` and ``default``, and of three runs at ``fine``.

Usage: python scripts/make_solver_reference.py [-o tests/data/solver_reference.json]
Refuses to overwrite an existing file unless --force is given (it is the frozen reference).
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rsm.reference import read_table  # noqa: E402
from solver import SOLVER_VERSION, LoadCase, load_params, simulate  # noqa: E402

FINE_ORDERS = (1, 20, 21)  # Table 6 run numbers also solved at fine: axial pull, oblique twist, oblique pull + twist


def record(res) -> dict:
    info = {k: v for k, v in res.info.items() if k != "wall_s"}
    return {"status": res.status, "reason": res.reason, "force_N": res.force_N, "time_s": res.time_s,
            "energies_Nmm": res.energies_Nmm, "info": info}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--output", default=str(ROOT / "tests" / "data" / "solver_reference.json"))
    ap.add_argument("--force", action="store_true", help="overwrite an existing reference")
    args = ap.parse_args(argv)
    out = Path(args.output)
    if out.exists() and not args.force:
        print(f"{out} exists (the frozen reference); use --force to overwrite", file=sys.stderr)
        return 2
    p = load_params()
    runs = []
    for row in read_table("table6_runs.csv").itertuples():
        case = LoadCase(float(row.angle_deg), float(row.pull_mm_s), float(row.twist_rad_s))
        fids = ("coarse", "default") + (("fine",) if int(row.order) in FINE_ORDERS else ())
        for fid in fids:
            t0 = time.perf_counter()
            res = simulate(case, p, fid)
            print(f"run {row.order:2d} {fid:7s} {res.status} F={res.force_N} t={res.time_s} "
                  f"({time.perf_counter() - t0:.1f} s)", flush=True)
            runs.append({"order": int(row.order), "inputs": {"angle_deg": case.angle_deg, "pull_mm_s": case.pull_mm_s,
                                                             "twist_rad_s": case.twist_rad_s},
                         "fidelity": fid, **record(res)})
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True).stdout.strip()
    data = {"about": "answers of the solver before issue 12's rewrite; see scripts/make_solver_reference.py",
            "solver_version": SOLVER_VERSION, "commit": commit, "runs": runs}
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(data, indent=1, allow_nan=False) + "\n")
    print(f"wrote {out} ({len(runs)} runs)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
