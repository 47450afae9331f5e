"""Issue 13's acceptance 1 on the real solver: synthetic measurements made with the solver itself
(the 36 design points of the study plus pure pulls at 0 and 90 deg, 5 mm/s), one effect of
solver/effects switched on at a value inside its bounds, 5% multiplicative noise on force and
time over an instrument's floor (rsm.calibrate.synthetic.RESOLUTION: 0.01 N, 1 ms, so that the
round-off force of a pure twist at 0 deg is measured as zero within 0.01 N, not to 5% of 1e-12 N;
the rows carry that sd); the loop starts from the default solver. For each planted effect: how often it is named
first, its parameter(s) recovered within 15%, the held-out weighted RMSE halved; for null data
(the default solver plus noise) how often anything is added. Clopper-Pearson 95% intervals and
the wall time of each loop. Writes reports/calibrate_rates.md.

A further cell plants an effect where the conditions cannot tell it from another: the tensile
test's one condition (a pure pull along the stalk, 90 deg at 5 mm/s) measured on AMBIGUOUS_SPECIMENS
specimens (each its own group). There a larger layer (layer_area) and a layer strengthened by the
rate (layer_rate, one rate, so one strength factor) raise the peak force and the time to it alike;
the loop, given just that pair, must report them ambiguous and add neither.

Every solve goes through one rsm.runs store (results/bench_calibrate.sqlite, gitignored), so the
seed-independent solves (the planted and default models at the conditions, the scan grids that
start each fit) are solved once and reused by every seed and by a rerun.

The loops run seed-major (seed 0 of every planted effect and of the null data, then seed 1, ...) and
the report is rewritten after every loop, so a run stopped at any time leaves the rates of the
loops that finished.

Environment (defaults are the reduced measurement; the issue's target is 10 seeds x >= 5 effects):
  CALIBRATE_BENCH_SEEDS    data sets per planted effect (3)
  CALIBRATE_BENCH_NULL     null data sets (3)
  CALIBRATE_BENCH_EFFECTS  planted effects, comma-separated names from PLANTED (layer_area,layer_rate)
  CALIBRATE_BENCH_CANDIDATES  the loop's candidates (default: the planted effects of the run)
  CALIBRATE_BENCH_FOLDS    held-out groups: 'angle' (default; leave one angle band out, 4 bands, so
                           each fit is refitted 4 times, not 38) or 'condition' (one group per
                           condition, the issue's wording; about 10x the solves)
  CALIBRATE_BENCH_AMBIGUOUS  data sets per planted effect of the ambiguous cell (CALIBRATE_BENCH_SEEDS)
  CALIBRATE_BENCH_MAX_EFFECTS  stop each loop after this many added effects (none: run it out; 1
                           measures "named first" at about half the cost, without the further-effect column)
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
sys.path.insert(0, str(ROOT / "benchmarks"))

from calibrate_common import rate, write_report  # noqa: E402
from rsm.calibrate.effects import from_solver_effect  # noqa: E402
from rsm.calibrate.loop import Settings, calibrate  # noqa: E402
from rsm.calibrate.solver_backend import SolverPredictor  # noqa: E402
from rsm.calibrate.synthetic import RESOLUTION, design_conditions, synthetic_measurements  # noqa: E402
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
# The ambiguous cell. layer_area is planted at 1.1, not at 1.2 as above: at 1.2 the 90 deg peak
# (16.4 N at coarse fidelity, base 11.1 N) is beyond what layer_rate reaches inside its bound
# (0.15 per decade: ~14.9 N), so that bound tells the two apart.
AMBIGUOUS_PAIR = ("layer_area", "layer_rate")
AMBIGUOUS_PLANTED = {"layer_area": {"layer_area_ratio": 1.1}, "layer_rate": {"layer_rate_sensitivity": 0.08}}
AMBIGUOUS_CONDITION = (90.0, 5.0, 0.0)
AMBIGUOUS_SPECIMENS = 6
ANGLE_BANDS_DEG = (20.0, 50.0, 75.0)   # band edges: [0, 20), [20, 50), [50, 75), [75, 90]
RELATIVE_NOISE = 0.05
# the data sets' seeds: SEED_BASE[kind] + the seed index
SEED_BASE = {"planted": 1000, "null": 5000, "ambiguous": 3000}


def regroup(data, folds: str):
    """The held-out groups: one per condition (as made), or one per angle band."""
    if folds == "condition":
        return data
    rows = tuple(replace(r, group=f"band{int(np.searchsorted(ANGLE_BANDS_DEG, r.condition.angle_deg, side='right'))}")
                 for r in data.rows)
    return replace(data, rows=rows)


def score(effect: str, result) -> dict:
    """One planted loop's outcome: named first, parameter(s) within 15%, held-out RMSE halved."""
    added = result.effects_added
    first = bool(added) and added[0]["effect"] == effect
    within = first and all(abs(added[0]["parameters"][p] / v - 1) <= 0.15 for p, v in PLANTED[effect].items())
    halved = bool(added) and added[0]["heldout_rmse_after"] < 0.5 * added[0]["heldout_rmse_before"]
    return {"first": first, "within": within, "halved": halved, "all": first and within and halved,
            "further": len(added) > 1}


def called_ambiguous(result) -> bool:
    """The ambiguous cell's outcome: the pair reported ambiguous and nothing added."""
    return result.ambiguous == (tuple(sorted(AMBIGUOUS_PAIR)),) and not result.effects_added


def wall_line(kind, ws):
    if not ws:
        return f"no {kind} loops"
    w = np.array([x[0] for x in ws])
    return (f"{kind} loops: median {np.median(w):.0f} s (min {np.min(w):.0f}, max {np.max(w):.0f}) over {len(ws)}, "
            f"{sum(x[1] for x in ws)} solves run, {sum(x[2] for x in ws)} reused")


def ambiguous_lines(cfg: dict, ambiguous: dict, walls: dict) -> list:
    if not cfg["n_ambiguous"]:
        return []
    values = "; ".join(f"{e}: " + ", ".join(f"{p} = {v:g}" for p, v in AMBIGUOUS_PLANTED[e].items())
                       for e in AMBIGUOUS_PAIR)
    angle, pull, twist = AMBIGUOUS_CONDITION
    lines = ["", "## Two effects the conditions cannot tell apart", "",
             f"Conditions: one, the tensile test's pure pull along the stalk ({angle:g} deg, {pull:g} mm/s, "
             f"{twist:g} rad/s), measured on {AMBIGUOUS_SPECIMENS} specimens (one group each; force and time, "
             f"the same noise). Candidates: {' and '.join(AMBIGUOUS_PAIR)} only. Planted: {values}. At one "
             "rate, layer_rate is one strength factor, and a stronger layer and a larger one raise the peak "
             "force and the time to it alike. Counted: the pair reported ambiguous and neither added.", "",
             "| planted | reported ambiguous, none added |", "|---|---|"]
    for effect in AMBIGUOUS_PAIR:
        got = ambiguous[effect]
        lines.append(f"| {effect} | {rate(sum(got), len(got))} |")
    lines += ["", f"- Wall time: {wall_line('ambiguous-cell', walls['ambiguous'])}."]
    return lines


def report(cfg: dict, outcomes: dict, nulls: list, walls: dict, solves: dict, ambiguous: dict) -> list:
    table = ["| planted | named first | parameter(s) within 15% | held-out RMSE halved | all three | "
             "a further effect added |", "|---|---|---|---|---|---|"]
    for effect in cfg["effects"]:
        got = outcomes[effect]
        n = len(got)
        values = ", ".join(f"{p} = {v:g}" for p, v in PLANTED[effect].items())
        cells = [rate(sum(g[k] for g in got), n) for k in ("first", "within", "halved", "all")]
        further = rate(sum(g["further"] for g in got), n) if cfg["max_effects"] is None else "not measured (max 1)"
        table.append(f"| {effect} ({values}) | " + " | ".join(cells) + f" | {further} |")
    folds = ("one per condition." if cfg["folds"] == "condition" else
             "four angle bands (0-20, 20-50, 50-75, 75-90 deg; leave one band out, a harder test than one "
             "condition out, chosen to keep the solve count affordable).")
    return ["# Calibration loop on the solver: recovery and false-add rates (issue 13, acceptance 1)", "",
            "Made by `make bench BENCH=calibrate` (benchmarks/bench_calibrate.py). The model is the solver "
            f"({cfg['fidelity']} fidelity), not a double; {cfg['n_conditions']} conditions (the 36 design points and "
            "pure pulls at 0 and 90 deg, 5 mm/s), force and time each measured once with 5% multiplicative noise "
            "over an instrument's floor (0.01 N, 1 ms; the rows carry that sd: see rsm/calibrate/synthetic.py); "
            f"candidates: {', '.join(cfg['candidates'])}; alpha = 0.05; held-out groups: " + folds,
            "Seeds run (of " + str(cfg["n_seeds"]) + " asked) per planted effect: "
            + ", ".join(f"{e} {len(v)}" for e, v in outcomes.items()) + f"; null {len(nulls)} of {cfg['n_null']} "
            "(the issue's target is 10 x >= 5 effects), seed-major. Rates with Clopper-Pearson 95% intervals."
            + ("" if cfg["max_effects"] is None else f" Each loop stops after {cfg['max_effects']} added effect(s)."),
            "", *table, "",
            f"- Null data (no effect planted): any effect added in {rate(sum(nulls), len(nulls))} of the data sets.",
            f"- Wall time of one loop ({cfg['workers']} workers, nice {os.nice(0)}): "
            f"{wall_line('planted', walls['planted'])}; {wall_line('null', walls['null'])}. In all (with making "
            f"the data): {solves['solved']} solves run, {solves['reused']} reused from the store (seed-independent "
            "solves, and a rerun's, are shared; a loop whose solves are all in the store takes seconds).",
            *ambiguous_lines(cfg, ambiguous, walls)]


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
    max_effects = os.environ.get("CALIBRATE_BENCH_MAX_EFFECTS")
    cfg = {"n_seeds": n_seeds, "n_null": n_null, "effects": effects, "candidates": cand_names,
           "folds": os.environ.get("CALIBRATE_BENCH_FOLDS", "angle"),
           "workers": int(os.environ.get("CALIBRATE_BENCH_WORKERS", "2")),
           "fidelity": os.environ.get("CALIBRATE_BENCH_FIDELITY", "coarse"),
           "max_effects": int(max_effects) if max_effects else None,
           "n_ambiguous": int(os.environ.get("CALIBRATE_BENCH_AMBIGUOUS", str(n_seeds)))}
    store_path = Path(os.environ.get("CALIBRATE_BENCH_STORE", str(ROOT / "results" / "bench_calibrate.sqlite")))
    store_path.parent.mkdir(parents=True, exist_ok=True)
    known = registry()
    candidates = tuple(from_solver_effect(known[n]) for n in cand_names)
    settings = Settings(relative_noise=RELATIVE_NOISE, max_effects=cfg["max_effects"])
    conds = design_conditions()
    cfg["n_conditions"] = len(conds)

    outcomes = {e: [] for e in effects}
    nulls, walls = [], {"planted": [], "null": [], "ambiguous": []}
    ambiguous = {e: [] for e in AMBIGUOUS_PAIR}
    pair = tuple(from_solver_effect(known[n]) for n in AMBIGUOUS_PAIR)
    store = RunStore(store_path)
    try:
        with SolverPredictor(store, lambda: make_executor(workers=cfg["workers"]), fidelity=cfg["fidelity"]) as predictor:
            # each kind of loop: its conditions (held-out groups), its candidates and its settings
            design_cell = (conds, True, candidates, settings)
            cells = {"planted": design_cell, "null": design_cell,
                     "ambiguous": ([AMBIGUOUS_CONDITION] * AMBIGUOUS_SPECIMENS, False, pair,
                                   Settings(relative_noise=RELATIVE_NOISE))}

            def one(planted: dict, seed: int, kind: str):
                conditions, banded, cands, cell_settings = cells[kind]
                data = synthetic_measurements(predictor, conditions, planted, seed=seed,
                                              relative_noise=RELATIVE_NOISE, resolution=RESOLUTION)
                if banded:
                    data = regroup(data, cfg["folds"])
                s0, r0 = predictor.solved, predictor.reused
                start = time.perf_counter()
                result = calibrate(data, predictor, cands, settings=cell_settings)
                walls[kind].append((time.perf_counter() - start, predictor.solved - s0, predictor.reused - r0))
                return result

            def solves():
                return {"solved": predictor.solved, "reused": predictor.reused}

            def write(**kw):
                write_report(report(cfg, outcomes, nulls, walls, solves(), ambiguous), "calibrate_rates.md", **kw)

            for seed in range(max(n_seeds, n_null, cfg["n_ambiguous"])):
                for effect in effects if seed < n_seeds else ():
                    result = one(PLANTED[effect], SEED_BASE["planted"] + seed, "planted")
                    outcomes[effect].append(score(effect, result))
                    print(f"{effect} seed {seed}: added {[(a['effect'], a['parameters']) for a in result.effects_added]}, "
                          f"ambiguous {result.ambiguous}, wall {walls['planted'][-1][0]:.0f} s", flush=True)
                    write(echo=False)
                if seed < n_null:
                    result = one({}, SEED_BASE["null"] + seed, "null")
                    nulls.append(bool(result.effects_added))
                    print(f"null seed {seed}: added {[a['effect'] for a in result.effects_added]}, "
                          f"wall {walls['null'][-1][0]:.0f} s", flush=True)
                    write(echo=False)
                for effect in AMBIGUOUS_PAIR if seed < cfg["n_ambiguous"] else ():
                    result = one(AMBIGUOUS_PLANTED[effect], SEED_BASE["ambiguous"] + seed, "ambiguous")
                    ambiguous[effect].append(called_ambiguous(result))
                    print(f"ambiguous cell, {effect} seed {seed}: ambiguous {result.ambiguous}, added "
                          f"{[a['effect'] for a in result.effects_added]}, wall {walls['ambiguous'][-1][0]:.0f} s", flush=True)
                    write(echo=False)
            final = solves()
    finally:
        store.close()
    write_report(report(cfg, outcomes, nulls, walls, final, ambiguous), "calibrate_rates.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
