"""The calibration loop's statistics on the closed-form double (rsm/calibrate/analytic_double.py),
not the solver: for each planted effect, how often it is named first, its parameter recovered
within 15% and the held-out weighted RMSE halved, and how often a further (false) effect is
added after it; the null data's any-addition rate; the aliased pair's ambiguity rate. Clopper-
Pearson 95% intervals. Conditions: the 36 design points of the study plus pure pulls at 0 and
90 deg; 5% multiplicative noise. Writes reports/calibrate_core_rates.md, with the median wall
time of one loop. (The solver-backed acceptance bench of issue 13 is benchmarks/bench_calibrate.py.)

Environment: CALIBRATE_BENCH_N (default 50) data sets per planted cell, CALIBRATE_BENCH_NULL (200).
"""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from calibrate_common import rate, write_report  # noqa: E402
from rsm.calibrate import analytic_double as ad  # noqa: E402
from rsm.calibrate.loop import Settings, calibrate  # noqa: E402
from rsm.calibrate.synthetic import design_conditions, synthetic_measurements  # noqa: E402

PLANTED = (("angle_dip", "dip_depth", 0.3), ("grip_compliance", "grip_compliance_mm_N", 0.05),
           ("rate_strength", "rate_beta", 0.2), ("twist_coupling", "twist_coupling_N_s", 1.5))
SETTINGS = Settings(relative_noise=0.05)


def one(planted, seed, noise=0.05):
    data = synthetic_measurements(ad.predictor(), design_conditions(), planted, seed=seed, relative_noise=noise)
    start = time.perf_counter()
    result = calibrate(data, ad.predictor(), tuple(ad.EFFECTS.values()), settings=SETTINGS)
    return result, time.perf_counter() - start


def main() -> int:
    n = int(os.environ.get("CALIBRATE_BENCH_N", "50"))
    n_null = int(os.environ.get("CALIBRATE_BENCH_NULL", "200"))
    walls = []
    lines = ["# Calibration loop on the closed-form double: recovery, false-add and ambiguity rates", "",
             "Made by `make bench BENCH=calibrate_core` (benchmarks/bench_calibrate_core.py). The model is the",
             "closed-form double of `rsm/calibrate/analytic_double.py`, not the solver; 38 conditions (the 36",
             "design points and pure pulls at 0 and 90 deg), force and time each measured once with 5%",
             "multiplicative noise; six candidate effects; alpha = 0.05. Rates with Clopper-Pearson 95% intervals.",
             "", "| planted | named first | parameter within 15% | held-out RMSE halved | all three | a further effect added |",
             "|---|---|---|---|---|---|"]
    for effect, parameter, value in PLANTED:
        first = within = halved = allthree = further = 0
        for seed in range(n):
            result, wall = one({parameter: value}, 1000 + seed)
            walls.append(wall)
            added = result.effects_added
            f = bool(added) and added[0]["effect"] == effect
            w = f and abs(added[0]["parameters"][parameter] / value - 1) <= 0.15
            h = bool(added) and added[0]["heldout_rmse_after"] < 0.5 * added[0]["heldout_rmse_before"]
            first, within, halved = first + f, within + w, halved + h
            allthree += f and w and h
            further += len(added) > 1
        lines.append(f"| {effect} ({parameter} = {value:g}) | {rate(first, n)} | {rate(within, n)} | "
                     f"{rate(halved, n)} | {rate(allthree, n)} | {rate(further, n)} |")
        print(lines[-1], flush=True)
    null_adds = 0
    for seed in range(n_null):
        result, wall = one({}, 5000 + seed)
        walls.append(wall)
        null_adds += bool(result.effects_added)
    weak = []
    for value in (0.1, 0.05):   # power at smaller effects: what the conservative rule costs
        k = 0
        for seed in range(n):
            result, wall = one({"dip_depth": value}, 3000 + seed)
            walls.append(wall)
            added = result.effects_added
            k += bool(added) and added[0]["effect"] == "angle_dip"
        weak.append(f"dip_depth = {value:g}: named first in {rate(k, n)}")
    wrong = 0
    for seed in range(n):   # null data whose noise is 7.5% while the loop assumes 5%
        result, wall = one({}, 7000 + seed, noise=0.075)
        walls.append(wall)
        wrong += bool(result.effects_added)
    amb = 0
    for seed in range(n):
        result, wall = one({"strength_scale": 1.3}, 9000 + seed)
        walls.append(wall)
        amb += result.ambiguous == (("layer_area", "layer_strength"),) and not result.effects_added
    lines += ["", f"- Null data (no effect planted): any effect added in {rate(null_adds, n_null)} of the data sets.",
              f"- Null data with 7.5% noise while the loop assumes 5% (noise underestimated by a third): any effect "
              f"added in {rate(wrong, n)}: the noise test is only as good as the noise model.",
              f"- Smaller planted effects (angle_dip): {'; '.join(weak)}.",
              f"- Aliased pair (layer_strength planted at 1.3; layer_area multiplies the force identically): reported "
              f"ambiguous, nothing added, in {rate(amb, n)}.",
              f"- Wall time of one loop: median {1000 * np.median(walls):.0f} ms "
              f"(min {1000 * np.min(walls):.0f}, max {1000 * np.max(walls):.0f}) over {len(walls)} loops."]
    write_report(lines, "calibrate_core_rates.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
