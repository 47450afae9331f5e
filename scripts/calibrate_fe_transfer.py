"""Issue 13, acceptance 3: the paper's FE model as a second data set.

Calibrates the solver (rsm.calibrate.transfer) on the FE model's 12 pull-only runs of Table 6,
the text's pure-pull values and pull-only curve, and the lab and orchard measurements (each rig
with its setup), then predicts the 24 Table 6 runs with twist and reports their RMS relative
difference in force and time before and after (the issue's target: <= 25% force, <= 30% time).

  .venv/bin/python scripts/calibrate_fe_transfer.py --effects grip_slip,fruit_weight \
      --store results/calibrate_fe.sqlite --workers 2 -o reports/calibrate_fe_model_transfer.md

Every solve goes through the store, so a rerun (or one sharing a store with `rsm calibrate` on
the measurements) reuses what is solved.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rsm.calibrate.effects import from_solver_effect  # noqa: E402
from rsm.calibrate.loop import Settings  # noqa: E402
from rsm.calibrate.measurements import load_measurements  # noqa: E402
from rsm.calibrate.solver_backend import SolverPredictor  # noqa: E402
from rsm.calibrate.transfer import combine, split_by_twist, transfer  # noqa: E402
from rsm.runs import RunStore  # noqa: E402
from rsm.runs.executors import make_executor  # noqa: E402

DATA = ROOT / "rsm" / "data" / "bao2024"
# Section 2.7.3: the paper's twist is "a velocity displacement of 5 mm/s in the X-axis direction" of a
# cylindrical coordinate system about the end effector's axis, whatever Table 6's rad/s label says.
PAPER_TANGENTIAL_MM_S = 5.0


def tangential_reading(data, radius_mm: float):
    """``data`` with every twisting row's twist read as Section 2.7.3 describes it: the tangential
    5 mm/s at the fruit's radius (rad/s = 5 / radius), the label kept in the row's note."""
    from dataclasses import replace

    w = PAPER_TANGENTIAL_MM_S / radius_mm
    rows = tuple(replace(r, condition=replace(r.condition, twist_rad_s=w),
                         note=f"{r.note}; twist read as 5 mm/s at {radius_mm:g} mm (label {r.condition.twist_rad_s:g} rad/s)")
                 if r.condition.twist_rad_s else r for r in data.rows)
    return replace(data, rows=rows)


def _pct(x):
    return "n/a" if x is None else f"{100 * x:.1f}%"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--effects", required=True, help="candidate effects, comma-separated (solver/candidates)")
    ap.add_argument("--store", default=str(ROOT / "results" / "calibrate_fe.sqlite"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--fidelity", default="coarse")
    ap.add_argument("--max-effects", type=int, default=None)
    ap.add_argument("--relative-noise", type=float, default=None)
    ap.add_argument("-o", "--output", default=str(ROOT / "reports" / "calibrate_fe_model_transfer.md"))
    ap.add_argument("--json", dest="json_path", default=None, metavar="PATH")
    ap.add_argument("--twist-reading", choices=("labelled", "tangential"), default="labelled",
                    help="the FE runs' twist: Table 6's rad/s about the end effector's axis (labelled), or "
                         "Section 2.7.3's 5 mm/s tangential at the fruit's radius (tangential)")
    args = ap.parse_args(argv)

    from solver.candidates import registry

    known = registry()
    names = [n.strip() for n in args.effects.split(",") if n.strip()]
    unknown = [n for n in names if n not in known]
    if unknown:
        print(f"--effects: unknown effect {unknown[0]!r}", file=sys.stderr)
        return 2
    candidates = tuple(from_solver_effect(known[n]) for n in names)
    fe = load_measurements(DATA / "bao2024_fe_model.csv")
    measured = load_measurements(DATA / "bao2024_measured.csv")
    fe_pull, fe_twist = split_by_twist(fe)
    table6_twist = fe_twist.select(groups=[g for g in fe_twist.groups() if g.startswith("table6_")])
    if args.twist_reading == "tangential":
        from solver import load_params

        table6_twist = tangential_reading(table6_twist, 0.5 * load_params().fruit_axial_diameter_mm)
    train = combine(fe_pull, measured, path="FE pull-only + measurements")
    settings = Settings(relative_noise=args.relative_noise, max_effects=args.max_effects)

    start = time.perf_counter()
    store = RunStore(Path(args.store))
    try:
        with SolverPredictor(store, lambda: make_executor(workers=args.workers), fidelity=args.fidelity) as predictor:
            out = transfer(train, table6_twist, predictor, candidates, settings=settings)
            solves = {"solved": predictor.solved, "reused": predictor.reused}
    finally:
        store.close()
    wall = time.perf_counter() - start
    res = out["calibration"]
    lines = ["# The paper's FE model as a second data set (issue 13, acceptance 3)", "",
             f"Made by `scripts/calibrate_fe_transfer.py --effects {args.effects} --twist-reading {args.twist_reading}` ({args.fidelity} fidelity, "
             f"{args.workers} workers; {wall / 60:.1f} min, {solves['solved']} solved, {solves['reused']} reused). "
             f"Training: {len(train.rows)} rows (the FE model's pull-only rows: Table 6's 12 pull-only runs and the "
             "text's pure pulls and pull-only curve; the lab and orchard measurements and the chuck's test, each rig with "
             f"its setup). Test: the {len(table6_twist.groups())} Table 6 runs with twist, the twist read as "
             + ("labelled (rad/s about the end effector's axis)" if args.twist_reading == "labelled" else
                "Section 2.7.3 describes it (5 mm/s tangential at the fruit's radius, 0.138 rad/s, for every label)")
             + ". Target: RMS relative "
             "difference <= 25% (force), <= 30% (time).", "",
             "| quantity | test rows | RMS rel. diff. before | after | target |", "|---|---|---|---|---|"]
    for q, target in (("force_N", 0.25), ("time_s", 0.30)):
        b, a = out["test_before"].get(q, {}), out["test_after"].get(q, {})
        met = a.get("rms_rel") is not None and a["rms_rel"] <= target and a.get("missing", 0) == 0
        lines.append(f"| {q} | {a.get('n', 0)} (+{a.get('missing', 0)} unanswered) | {_pct(b.get('rms_rel'))} | "
                     f"{_pct(a.get('rms_rel'))} | {100 * target:.0f}% {'met' if met else 'missed'} |")
    lines += ["", "Effects added on the training set: "
              + (", ".join(f"{a['effect']} (" + ", ".join(f"{k} = {v:.4g}" for k, v in a["parameters"].items()) + ")"
                           for a in res.effects_added) or "none")
              + f"; ambiguous: {', '.join(map(str, res.ambiguous)) or 'none'}.", "",
              "| run | angle | pull | twist | quantity | FE model | before | after |", "|---|---|---|---|---|---|---|---|"]
    for r in out["rows"]:
        fmt = (lambda v: "-" if v is None else f"{v:.3g}")
        lines.append(f"| {r['group']} | {r['angle_deg']:g} | {r['pull_mm_s']:g} | {r['twist_rad_s']:g} | {r['quantity']} | "
                     f"{r['value']:.3g} | {fmt(r['before'])} | {fmt(r['after'])} |")
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    Path(args.output).write_text("\n".join(lines) + "\n")
    if args.json_path:
        Path(args.json_path).write_text(json.dumps({"calibration": res.to_json(), "rows": out["rows"],
                                                    "test_before": out["test_before"], "test_after": out["test_after"],
                                                    "parameters": out["parameters"], "solves": solves,
                                                    "wall_s": wall}, indent=2, default=float))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
