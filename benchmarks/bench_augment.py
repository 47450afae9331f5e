"""rsm augment on seeded data sets: pydoe's default 3-factor CCD (22 runs, factors coded over
[-1, +1], axial points at +-1.826), where x1^2 x2 (A^2 B), x2 x3^2 (B C^2) and x2^3 coincide after
the quadratic base, with A^2 B planted at SNR 2 (rsm.diagnose.simulate, "lacking" basis). Each data
set is diagnosed; when the diagnosis stops on an ambiguous group holding A^2 B, rsm augment's four
T-optimal runs (inside the factor box) are added, responses simulated there from the same truth with
fresh noise, and the augmented 26 runs diagnosed again. Baseline: four runs drawn uniformly in the
box, added to every data set. Success: A^2 B is the first effect the second diagnosis adds.
Rates with Clopper-Pearson 95% intervals; also the rate within the data sets the first diagnosis
flagged as ambiguous, and the median ms per data set of each arm.

Environment: AUGMENT_BENCH_N (default 200) data sets. Run under `nice -n 10` on a shared machine.
Writes reports/bench_augment.md and reports/bench_augment.json.
"""
from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pydoe import ccdesign  # noqa: E402

from rsm.diagnose.simulate import Scenario, clopper_pearson  # noqa: E402
from rsm.diagnose.simulate_augment import ARMS, augment_trial  # noqa: E402
from rsm.factors import Factor  # noqa: E402
from rsm.format import markdown_table  # noqa: E402

FACTORS = (Factor("x1", -1, 1), Factor("x2", -1, 1), Factor("x3", -1, 1))


def _ci(k, n):
    lo, hi = clopper_pearson(k, n)
    return {"k": int(k), "n": int(n), "rate": k / n if n else float("nan"), "ci95": [lo, hi]}


def _fmt(c):
    return f"{c['k']}/{c['n']} = {c['rate']:.3f} [{c['ci95'][0]:.3f}, {c['ci95'][1]:.3f}]" if c["n"] else "-"


def main() -> int:
    n = int(os.environ.get("AUGMENT_BENCH_N", 200))
    sc = Scenario(ccdesign(3), FACTORS, "a2b", 2.0)
    results, ms = {}, {}
    for arm in ARMS:
        outs, times = [], []
        for seed in range(n):
            t0 = time.perf_counter()
            outs.append(augment_trial(sc, seed, arm))
            times.append(time.perf_counter() - t0)
            if (seed + 1) % 20 == 0:
                print(f"{arm}: {seed + 1}/{n} data sets", flush=True)
        results[arm] = outs
        ms[arm] = 1000 * float(np.median(times))
    amb = np.array([o.ambiguous_before for o in results["t_optimal"]])
    rows = {}
    for arm, outs in results.items():
        hit = np.array([o.hit for o in outs])
        rows[arm] = {"all": _ci(hit.sum(), n), "ambiguous_first": _ci(hit[amb].sum(), int(amb.sum())),
                     "median_ms_per_data_set": ms[arm]}
    lam = [o.min_noncentrality for o in results["t_optimal"] if o.ambiguous_before]
    doc = {"design": "pydoe ccdesign(3), 22 runs", "planted": "x1^2:x2 at SNR 2 (lacking basis)", "new_runs": 4,
           "data_sets": n, "ambiguous_first": _ci(int(amb.sum()), n), "arms": rows,
           "t_optimal_min_noncentrality_median": float(np.median(lam)) if lam else None}
    out = ROOT / "reports"
    out.mkdir(exist_ok=True)
    (out / "bench_augment.json").write_text(json.dumps(doc, indent=2) + "\n")
    md = ["# rsm augment: telling aliased cubic terms apart (bench_augment)", "",
          f"{n} seeded data sets on pydoe's 3-factor CCD (22 runs) with x1^2:x2 planted at SNR 2; the first "
          f"diagnosis stopped on an ambiguous group holding it in {_fmt(doc['ambiguous_first'])}.", ""]
    md += markdown_table([[label, _fmt(rows[arm]["all"]), _fmt(rows[arm]["ambiguous_first"]),
                           f"{rows[arm]['median_ms_per_data_set']:.0f}"]
                          for arm, label in (("t_optimal", "rsm augment (T-optimal, maximin)"),
                                             ("random", "4 uniform random runs in the box"))],
                         ["arm", "A^2 B first after 4 added runs (all data sets)", "... among those flagged ambiguous",
                          "median ms / data set"]).splitlines()
    md += ["", "The T-optimal arm adds runs only when the first diagnosis reports an ambiguous group holding the "
           "planted term (otherwise it counts as a miss in the first column); the random arm adds its runs to every "
           "data set. Intervals: Clopper-Pearson 95%. "
           f"Median smallest non-centrality reached by the T-optimal runs: {doc['t_optimal_min_noncentrality_median']:.3g}.", ""]
    (out / "bench_augment.md").write_text("\n".join(md))
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main())
