"""Issue 13, acceptance 1, with the issue's literal held-out groups (one per condition) beside the
bench's (four angle bands), on chosen seeds of the calibrate bench's data.

    python scripts/calibrate_condition_folds.py EFFECT:SEED [EFFECT:SEED ...]

EFFECT is a planted effect of benchmarks/bench_calibrate.py (PLANTED) or ``null`` (no effect);
SEED the bench's seed index (the data are the bench's: the same seeds, conditions, noise and
candidates, through the same store, results/bench_calibrate.sqlite). Each loop stops after its first
addition (the bench's CALIBRATE_BENCH_MAX_EFFECTS=1 reading). Prints one Markdown row per loop and
grouping: what was added, the parameter, the held-out weighted RMSE before and after, the wall time
and the solves. One loop with one group per condition costs about ten times the bench's (38 groups
refitted instead of 4). The numbers are quoted in reports/calibrate_rates.md.
"""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_calibrate import PLANTED, RELATIVE_NOISE, SEED_BASE, regroup, score  # noqa: E402
from rsm.calibrate.effects import from_solver_effect  # noqa: E402
from rsm.calibrate.loop import Settings, calibrate  # noqa: E402
from rsm.calibrate.solver_backend import SolverPredictor  # noqa: E402
from rsm.calibrate.synthetic import RESOLUTION, design_conditions, synthetic_measurements  # noqa: E402
from rsm.runs import RunStore  # noqa: E402
from rsm.runs.executors import make_executor  # noqa: E402

CANDIDATES = ("layer_area", "layer_rate", "fruit_weight", "stalk_eccentricity", "branch_clamp")  # the bench's table


def parse(arg: str) -> tuple[str, int]:
    effect, _, seed = arg.partition(":")
    if effect != "null" and effect not in PLANTED or not seed.isdigit():
        raise ValueError(f"{arg!r}: expected EFFECT:SEED with EFFECT null or one of {', '.join(PLANTED)}")
    return effect, int(seed)


def main(argv: list[str]) -> int:
    try:
        loops = [parse(a) for a in argv] or [("null", 0)]
    except ValueError as exc:
        print(f"calibrate_condition_folds: {exc}", file=sys.stderr)
        return 2
    from solver.candidates import registry

    known = registry()
    cands = tuple(from_solver_effect(known[n]) for n in CANDIDATES)
    settings = Settings(relative_noise=RELATIVE_NOISE, max_effects=1)
    store = RunStore(Path(os.environ.get("CALIBRATE_BENCH_STORE", str(ROOT / "results" / "bench_calibrate.sqlite"))))
    print("| planted | seed | held-out groups | added | parameter(s) | held-out RMSE before -> after | "
          "named first, within 15%, halved | wall | solves |\n|---|---|---|---|---|---|---|---|---|")
    try:
        with SolverPredictor(store, lambda: make_executor(workers=2), fidelity="coarse") as pr:
            for effect, seed in loops:
                kind = "null" if effect == "null" else "planted"
                planted = {} if kind == "null" else PLANTED[effect]
                data = synthetic_measurements(pr, design_conditions(), planted, seed=SEED_BASE[kind] + seed,
                                              relative_noise=RELATIVE_NOISE, resolution=RESOLUTION)
                for folds in ("angle", "condition"):
                    start, solved0 = time.perf_counter(), pr.solved
                    r = calibrate(regroup(data, folds), pr, cands, settings=settings)
                    a = r.effects_added[0] if r.effects_added else None
                    verdict = "—" if effect == "null" else ", ".join(
                        "yes" if v else "no" for k, v in score(effect, r).items() if k in ("first", "within", "halved"))
                    params = ", ".join(f"{p} = {v:.4g}" for p, v in a["parameters"].items()) if a else "—"
                    rmse = f"{a['heldout_rmse_before']:.3f} -> {a['heldout_rmse_after']:.3f}" if a else "—"
                    print(f"| {effect} | {seed} | {folds} | {a['effect'] if a else 'none'} | {params} | {rmse} | "
                          f"{verdict} | {time.perf_counter() - start:.0f} s | {pr.solved - solved0} |", flush=True)
    finally:
        store.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
