"""Issue 13's acceptance 1 on the real solver: synthetic measurements made with the solver itself
(the 36 design points of the study plus pure pulls at 0 and 90 deg, 5 mm/s), one effect of
solver/effects switched on at a value inside its bounds, 5% multiplicative noise on force and
time; the loop starts from the default solver. For each planted effect: how often it is named
first, its parameter(s) recovered within 15%, the held-out weighted RMSE halved; for null data
(the default solver plus noise) how often anything is added. Clopper-Pearson 95% intervals and
the wall time of each loop. Writes reports/calibrate_rates.md.

Every solve goes through one rsm.runs store (results/bench_calibrate.sqlite, gitignored), so the
seed-independent solves (the planted and default models at the conditions, the scan grids that
start each fit) are solved once and reused by every seed and by a rerun.

Environment (defaults are the reduced measurement; the issue's target is 10 seeds x >= 5 effects):
  CALIBRATE_BENCH_SEEDS    data sets per planted effect (3)
  CALIBRATE_BENCH_NULL     null data sets (3)
  CALIBRATE_BENCH_EFFECTS  planted effects, comma-separated names from PLANTED (layer_area,layer_rate)
  CALIBRATE_BENCH_CANDIDATES  the loop's candidates (default: the planted effects of the run)
  CALIBRATE_BENCH_FOLDS    held-out groups: 'angle' (default; leave one angle band out, 4 bands, so
                           each fit is refitted 4 times, not 38) or 'condition' (one group per
                           condition, the issue's wording; about 10x the solves)
  CALIBRATE_BENCH_WORKERS  solver processes (2)
  CALIBRATE_BENCH_FIDELITY solver fidelity (coarse)
  CALIBRATE_BENCH_STORE    the store (results/bench_calibrate.sqlite)
"""
from __future__ import annotations

import os
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rsm.calibrate.effects import from_solver_effect  # noqa: E402
from rsm.calibrate.loop import Settings, calibrate  # noqa: E402
from rsm.calibrate.solver_backend import SolverPredictor  # noqa: E402
from rsm.calibrate.synthetic import synthetic_measurements  # noqa: E402
from rsm.designs import preset_design  # noqa: E402
from rsm.diagnose.simulate import clopper_pearson  # noqa: E402
from rsm.runs import RunStore  # noqa: E402
from rsm.runs.executors import make_executor  # noqa: E402

# Planted values, each inside the effect's bounds (solver/effects) and large enough to matter.
PLANTED = {
    "layer_area": {"layer_area_ratio": 1.2},
    "layer_rate": {"layer_rate_sensitivity": 0.08},
    "fruit_weight": {"fruit_mass_kg": 0.29},
    "stalk_eccentricity": {"stalk_eccentricity_mm": 3.0},
    "branch_clamp": {"branch_clamp_compliance_rad_Nmm": 0.02},
    "grip_compliance": {"grip_axial_compliance_mm_N": 0.1, "grip_torsional_compliance_rad_Nmm": 0.02},
}
ANGLE_BANDS_DEG = (20.0, 50.0, 75.0)   # band edges: [0, 20), [20, 50), [50, 75), [75, 90]
RELATIVE_NOISE = 0.05


def conditions():
    table = preset_design("bao2024").table[["angle_deg", "pull_mm_s", "twist_rad_s"]]
    return [tuple(map(float, r)) for r in table.itertuples(index=False)] + [(0.0, 5.0, 0.0), (90.0, 5.0, 0.0)]


def regroup(data, folds: str):
    """The held-out groups: one per condition (as made), or one per angle band."""
    if folds == "condition":
        return data
    rows = tuple(replace(r, group=f"band{int(np.searchsorted(ANGLE_BANDS_DEG, r.condition.angle_deg, side='right'))}")
                 for r in data.rows)
    return replace(data, rows=rows)


def rate(k, n):
    if n == 0:
        return "0/0"
    lo, hi = clopper_pearson(k, n)
    return f"{k}/{n} = {k / n:.2f} [{lo:.2f}, {hi:.2f}]"


def main() -> int:
    from solver.candidates import registry

    n_seeds = int(os.environ.get("CALIBRATE_BENCH_SEEDS", "3"))
    n_null = int(os.environ.get("CALIBRATE_BENCH_NULL", "3"))
    effects = [e.strip() for e in os.environ.get("CALIBRATE_BENCH_EFFECTS", "layer_area,layer_rate").split(",") if e.strip()]
    unknown = [e for e in effects if e not in PLANTED]
    if unknown:
        print(f"CALIBRATE_BENCH_EFFECTS: unknown {unknown[0]!r} (known: {', '.join(PLANTED)})", file=sys.stderr)
        return 2
    cand_names = [e.strip() for e in os.environ.get("CALIBRATE_BENCH_CANDIDATES", ",".join(effects)).split(",") if e.strip()]
    folds = os.environ.get("CALIBRATE_BENCH_FOLDS", "angle")
    workers = int(os.environ.get("CALIBRATE_BENCH_WORKERS", "2"))
    fidelity = os.environ.get("CALIBRATE_BENCH_FIDELITY", "coarse")
    store_path = Path(os.environ.get("CALIBRATE_BENCH_STORE", str(ROOT / "results" / "bench_calibrate.sqlite")))
    store_path.parent.mkdir(parents=True, exist_ok=True)
    known = registry()
    candidates = tuple(from_solver_effect(known[n]) for n in cand_names)
    settings = Settings(relative_noise=RELATIVE_NOISE)
    conds = conditions()

    walls, lines, solves = [], [], {"solved": 0, "reused": 0}
    store = RunStore(store_path)
    try:
        with SolverPredictor(store, lambda: make_executor(workers=workers), fidelity=fidelity) as predictor:
            def one(planted: dict, seed: int):
                data = regroup(synthetic_measurements(predictor, conds, planted, seed=seed,
                                                      relative_noise=RELATIVE_NOISE), folds)
                s0, r0 = predictor.solved, predictor.reused
                start = time.perf_counter()
                result = calibrate(data, predictor, candidates, settings=settings)
                wall = time.perf_counter() - start
                walls.append((wall, predictor.solved - s0, predictor.reused - r0))
                return result

            table = ["| planted | named first | parameter(s) within 15% | held-out RMSE halved | all three | "
                     "a further effect added |", "|---|---|---|---|---|---|"]
            for effect in effects:
                planted = PLANTED[effect]
                first = within = halved = allthree = further = 0
                for seed in range(n_seeds):
                    result = one(planted, 1000 + seed)
                    added = result.effects_added
                    f = bool(added) and added[0]["effect"] == effect
                    w = f and all(abs(added[0]["parameters"][p] / v - 1) <= 0.15 for p, v in planted.items())
                    h = bool(added) and added[0]["heldout_rmse_after"] < 0.5 * added[0]["heldout_rmse_before"]
                    first, within, halved = first + f, within + w, halved + h
                    allthree += f and w and h
                    further += len(added) > 1
                    print(f"{effect} seed {seed}: added {[(a['effect'], a['parameters']) for a in added]}, "
                          f"ambiguous {result.ambiguous}, wall {walls[-1][0]:.0f} s", flush=True)
                values = ", ".join(f"{p} = {v:g}" for p, v in planted.items())
                table.append(f"| {effect} ({values}) | {rate(first, n_seeds)} | {rate(within, n_seeds)} | "
                             f"{rate(halved, n_seeds)} | {rate(allthree, n_seeds)} | {rate(further, n_seeds)} |")
            null_adds = 0
            for seed in range(n_null):
                result = one({}, 5000 + seed)
                null_adds += bool(result.effects_added)
                print(f"null seed {seed}: added {[a['effect'] for a in result.effects_added]}, "
                      f"wall {walls[-1][0]:.0f} s", flush=True)
            solves = {"solved": predictor.solved, "reused": predictor.reused}
    finally:
        store.close()

    def wall_line(kind, ws):
        if not ws:
            return f"no {kind} loops"
        w = np.array([x[0] for x in ws])
        return (f"{kind} loops: median {np.median(w):.0f} s (min {np.min(w):.0f}, max {np.max(w):.0f}) over {len(ws)}, "
                f"{sum(x[1] for x in ws)} solves run, {sum(x[2] for x in ws)} reused")
    n_planted = len(effects) * n_seeds
    lines = ["# Calibration loop on the solver: recovery and false-add rates (issue 13, acceptance 1)", "",
             "Made by `make bench BENCH=calibrate` (benchmarks/bench_calibrate.py). The model is the solver "
             f"({fidelity} fidelity), not a double; {len(conds)} conditions (the 36 design points and pure pulls at 0 "
             "and 90 deg, 5 mm/s), force and time each measured once with 5% multiplicative noise; candidates: "
             f"{', '.join(cand_names)}; alpha = 0.05; held-out groups: "
             + ("one per condition." if folds == "condition" else
                "four angle bands (0-20, 20-50, 50-75, 75-90 deg; leave one band out, a harder test than one "
                "condition out, chosen to keep the solve count affordable)."),
             f"Seeds: {n_seeds} per planted effect, {n_null} null (the issue's target is 10 x >= 5 effects). "
             "Rates with Clopper-Pearson 95% intervals.", "", *table, "",
             f"- Null data (no effect planted): any effect added in {rate(null_adds, n_null)} of the data sets.",
             f"- Wall time of one loop ({workers} workers, shared machine): {wall_line('planted', walls[:n_planted])}; "
             f"{wall_line('null', walls[n_planted:])}. In all (with making the data): {solves['solved']} solves run, "
             f"{solves['reused']} reused from the store (seed-independent solves, and a rerun's, are shared; a "
             "loop whose solves are all in the store takes seconds)."]
    text = "\n".join(lines) + "\n"
    out = ROOT / "reports" / "calibrate_rates.md"
    out.parent.mkdir(exist_ok=True)
    out.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
