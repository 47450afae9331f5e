"""rsm diagnose at larger N: first-added recovery rate of each planted effect type at SNR 1, 2, 3,
the null any-addition rate, ambiguity on aliased designs and the held-out RMSE ratio, with
Clopper-Pearson 95% intervals, on the 36-run bao2024 design and pydoe's default 3-factor CCD.
Then the detection gate's cells (issue 15): the null control with harmless extra columns with and
without the new tests, block shifts in blocked CCDs and Box-Behnken designs, a planted covariate
beside a correlated harmless one, and one outlying run (with and without a planted effect).
Writes reports/diagnose_rates.md; timing (mean ms per diagnosed data set over each cell, against a
plain OLS fit of the base model measured in the same process before and after the cells) goes to
reports/bench_diagnose.md.

Environment: DIAGNOSE_BENCH_N (default 200) data sets per cell, DIAGNOSE_BENCH_NULL (default 500),
DIAGNOSE_BENCH_OUTLIER (default 600) per cell of the outlier table: its planted-first rates lie
within 2 points of the 90% acceptance line on the 22-run CCD, where 200 data sets leave a binomial
sd of 2.1 points (cheap cells: about 0.07 s a data set).
"""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pydoe import bbdesign, ccdesign  # noqa: E402
from scipy import stats  # noqa: E402

from rsm.diagnose.detect import PLAIN_SHARE  # noqa: E402
from rsm.diagnose.select import SelectConfig  # noqa: E402
from rsm.diagnose.simulate import (LOG_AMPLITUDE, LOG_SIGMA, Scenario, blocked_design, clopper_pearson,  # noqa: E402
                                   conditional_power, draw_truth, expected_key, make_dataset, trial)
from rsm.factors import Factor  # noqa: E402
from rsm.format import markdown_table  # noqa: E402
from rsm.reference import read_table  # noqa: E402
from rsm.terms import model_matrix, model_terms  # noqa: E402

NAMES = ["x1", "x2", "x3"]
PLANTED = ("a2b", "cube", "covariate", "drift", "block", "log")
SNRS = (1.0, 2.0, 3.0)
# (basis, SNRs): the acceptance basis at every SNR; the raw-column reading at SNR 2 for comparison
BASES = (("lacking", SNRS), ("raw", (2.0,)))
CORR_MIN = SelectConfig().corr_min  # canonical correlation from which candidates are tested against each other
DRIFT = "run_order:run (linear drift)"


def designs():
    runs = read_table("table6_runs.csv")
    fb = (Factor("x1", 0, 90), Factor("x2", 0, 10), Factor("x3", 0, 3.14))
    x = runs[["angle_deg", "pull_mm_s", "twist_rad_s"]].to_numpy(float)
    xb = np.column_stack([f.code(x[:, j]) for j, f in enumerate(fb)])
    fc = (Factor("x1", -1, 1), Factor("x2", -1, 1), Factor("x3", -1, 1))
    return {"bao2024 (36 runs)": (xb, fb), f"CCD (pydoe default, {len(ccdesign(3))} runs)": (ccdesign(3), fc)}


def blocked_designs():
    """name -> (coded design, factors, block labels): CCDs and Box-Behnken designs in 2-4 blocks."""
    out = {}
    for name, x, b in (("CCD, 3 factors, 2 blocks", ccdesign(3), 2), ("CCD, 4 factors, 4 blocks", ccdesign(4), 4),
                       ("Box-Behnken, 3 factors (6 centre), 2 blocks", bbdesign(3, center=6), 2),
                       ("Box-Behnken, 4 factors, 3 blocks", bbdesign(4), 3)):
        f = tuple(Factor(f"x{i + 1}", -1, 1) for i in range(x.shape[1]))
        out[f"{name} ({len(x)} runs)"] = (x, f, blocked_design(x, b, seed=0))
    return out


def _ci(k, n):
    lo, hi = clopper_pearson(k, n)
    return f"{k / n:.3f} [{lo:.3f}, {hi:.3f}]"


def ols_baseline_reps_ms(reps: int = 21, fits: int = 200) -> list[float]:
    """ms per np.linalg.lstsq fit of the quadratic base on the 36-run design, one value per repeat."""
    x = next(iter(designs().values()))[0]
    X0 = model_matrix(x, model_terms(3, "quadratic"))
    y = np.random.default_rng(0).normal(size=len(x))
    out = []
    for _ in range(reps):
        t0 = time.perf_counter()
        for _ in range(fits):
            np.linalg.lstsq(X0, y, rcond=None)
        out.append(1000 * (time.perf_counter() - t0) / fits)
    return out


def main() -> int:
    # the baseline is timed before and after the cells: a single short measurement at the end
    # once read 2.6x its fresh-process value, which would have scaled every ratio
    base_before = ols_baseline_reps_ms()
    n = int(os.environ.get("DIAGNOSE_BENCH_N", 200))
    n_null = int(os.environ.get("DIAGNOSE_BENCH_NULL", 500))
    n_outlier = int(os.environ.get("DIAGNOSE_BENCH_OUTLIER", 600))
    rows, timing = [], []
    for dname, (x, f) in designs().items():
        sc0 = Scenario(x, f, "none", 0.0)
        t0 = time.perf_counter()
        outs = [trial(sc0, s) for s in range(n_null)]
        ms = 1000 * (time.perf_counter() - t0) / n_null
        k = sum(o.n_added > 0 for o in outs)
        rows.append((dname, "none (null)", "-", f"any addition {_ci(k, n_null)}", "-", "-",
                     f"{np.median([o.heldout_ratio for o in outs]):.3f}", "-", n_null))
        print(f"{dname} null: any-addition {_ci(k, n_null)}", flush=True)
        for basis, snrs in BASES:
            for kind in PLANTED:
                for snr in snrs:
                    sc = Scenario(x, f, kind, snr, snr_basis=basis)
                    key = expected_key(sc, NAMES)
                    t0 = time.perf_counter()
                    outs = [trial(sc, 10_000 + s) for s in range(n)]
                    if basis == "lacking":
                        timing.append((dname, kind, snr, 1000 * (time.perf_counter() - t0) / n))
                    hit = sum(o.first == key for o in outs)
                    amb = sum(key in o.ambiguous for o in outs)
                    wrong = sum(o.first not in ("", key) for o in outs)
                    rows.append((dname, kind if basis == "lacking" else f"{kind} (raw basis)", f"{snr:g}",
                                 _ci(hit, n), _ci(amb, n), _ci(wrong, n),
                                 f"{np.median([o.heldout_ratio for o in outs]):.3f}",
                                 f"{np.median([o.heldout_ratio_truth for o in outs]):.3f}", n))
                    print(f"{dname} {basis} {kind} SNR {snr:g}: first {_ci(hit, n)}, ambiguous {_ci(amb, n)}, "
                          f"wrong {_ci(wrong, n)}, held-out {rows[-1][6]}", flush=True)
    gate_lines = gate_cells(n, n_null, n_outlier, timing)
    lines = ["# rsm diagnose: recovery, null and held-out rates", "",
             "Generated by `make bench BENCH=diagnose` (benchmarks/bench_diagnose.py). Rates with Clopper-Pearson "
             "95% intervals. SNR = RMS over the runs of the planted effect / noise sd, where the planted "
             "effect is the part of its mean response that the quadratic base model cannot represent on the "
             "design (its residual after projection onto the base model's columns over the runs; the "
             "'lacking' basis, see rsm/diagnose/simulate.py). For `log` the noise is multiplicative, "
             f"log y = mu(x) + N(0, s^2) with the centred mu of RMS {LOG_AMPLITUDE:g}, and s is set so that "
             "the part of E[y] a quadratic in y cannot represent has SNR times the RMS noise sd of y. "
             "Rows marked 'raw basis' read SNR as the RMS of the whole centred planted column instead "
             "(part of it is absorbed by the quadratic base), and for `log` as the RMS of the centred mu / "
             f"{LOG_SIGMA:g} with s = {LOG_SIGMA:g}: the reading of the previous version of this table. "
             "Default settings: alpha 0.05, Holm, 10-fold CV repeated twice, selection frequency > 0.5 (a "
             "fold picks an effect when its own selection finds a candidate significant after Holm and "
             "attributes the step to it, even where it cannot tell it from a correlated one; "
             "rsm/diagnose/select.py), "
             "max 2 effects. Columns aux (normal), batch (2 balanced levels) and run (random order) are in "
             "every data set, so every candidate kind competes in every cell.", "",
             "`first`: the planted effect is the first effect added. `ambiguous`: the selection stopped on an "
             "alias group that contains the planted effect. `wrong`: another effect was added first. "
             "`held-out ratio`: median over data sets of RMSE(final)/RMSE(base) on a fresh data set from the "
             "same generator (new noise and extra columns); `true-model ratio`: the same for the noise-free "
             "truth, the best any correction can reach.", "",
             ]
    lines += _table(["design", "planted", "SNR", "first", "ambiguous", "wrong", "held-out ratio", "true-model ratio",
                     "N"], rows)
    lines += [""] + gate_lines
    out = ROOT / "reports"
    out.mkdir(exist_ok=True)
    (out / "diagnose_rates.md").write_text("\n".join(lines) + "\n")
    # timing against a plain OLS fit of the base model on the same design (same process)
    base_after = ols_baseline_reps_ms()
    base_ms = float(np.median(base_before + base_after))
    tl = ["# bench: diagnose", "",
          f"Baseline: one OLS fit of the quadratic base (36 runs, np.linalg.lstsq): {base_ms:.4f} ms, the median of "
          f"{len(base_before)} repeats of 200 fits before the cells and {len(base_after)} after (medians "
          f"{np.median(base_before):.4f} ms before, {np.median(base_after):.4f} ms after). Each cell's time is the "
          "mean over its data sets; ratios are against the pooled baseline.", ""]
    tl += _table(["design", "planted", "SNR", "ms per data set (generate + diagnose + held-out)", "ratio to baseline"],
                 [[d, k, f"{s:g}", f"{m:.1f}", f"{m / base_ms:.0f}"] for d, k, s, m in timing])
    (out / "bench_diagnose.md").write_text("\n".join(tl) + "\n")
    print(f"wrote {out / 'diagnose_rates.md'} and {out / 'bench_diagnose.md'}")
    return 0


def _rate(flags):
    flags = list(flags)
    return _ci(int(sum(flags)), len(flags)) if flags else "-"


def outlier_power(sc: Scenario, shift_sd=(5.0, 8.0), alpha=0.05) -> tuple[float, int]:
    """Exact power of the first Holm step (Bonferroni over the family) for one run shifted by a
    uniform draw in ``shift_sd`` noise sd, averaged over the runs: the externally studentised
    residual of the shifted run is noncentral t (n - p - 1 df, ncp shift * sqrt(1 - h))."""
    from rsm.diagnose.core import build_diagnosis_problem
    from rsm.diagnose.detect import detection_family
    from rsm.diagnose.linalg import hat_diagonal
    rng = np.random.default_rng(0)
    df_ = make_dataset(sc, draw_truth(sc, rng), rng)
    prob = build_diagnosis_problem(df_, list(sc.factors), "y", order_column="run")
    m = detection_family(prob.y, prob.X0, prob.x_coded, prob.order, prob.candidates, prob.offset)[3]
    h = hat_diagonal(prob.X0)
    dof = len(prob.y) - prob.X0.shape[1] - 1
    crit = stats.t.isf(alpha / (2 * m), dof)
    shifts = np.linspace(*shift_sd, 61)
    pw = [np.mean(stats.nct.sf(crit, dof, d * np.sqrt(1 - h)))  # the far tail (|T| > crit, T < 0) is < 1e-9
          for d in shifts]
    return float(np.mean(pw)), m


def gate_cells(n: int, n_null: int, n_outlier: int, timing: list) -> list[str]:
    """The detection gate's acceptance cells (issue 15) as Markdown lines."""
    plain = designs()
    blocked = blocked_designs()
    lines = ["## Detection gate (issue 15)", "",
             "The detection family: omnibus tests, a partial F test of each candidate outside the factor space "
             "(covariates, blocks, run-order drift) added to the base model (its p value the weighted Bonferroni "
             f"combination, {PLAIN_SHARE:g} : {1 - PLAIN_SHARE:g}, of the test on all runs and the tests with each run left out in turn, so "
             "one bad run masks it less), and one externally studentised "
             "residual test per run, Holm-adjusted together (the adjustment of statsmodels' multipletests, method 'holm', computed by rsm.diagnose.attribute.holm, which a test checks equal); runs "
             "whose outlier test rejects are left out of the search, and so are runs that reject once the effect "
             "found (the selection's first; the family's candidate outside the factor space where the selection "
             "would add none, or one outside the factor space that the family did not find) is in the "
             "model (Bonferroni over the family). 'Without the new tests' is the gate of "
             "issue 6 (omnibus tests only, no run left out). Blocked designs (rsm/diagnose/simulate.py "
             "`blocked_design`, seed 0): centre points dealt across the blocks, the other runs dealt so the "
             "block columns are as close to orthogonal to the quadratic as an exchange search finds; rows in "
             "run order (blocks in sequence, randomised within), `run` = 1..n declared as the order column, "
             "`block` a text column; `aux` (normal), `batch` (2 levels) are present too. Kind block there "
             "shifts one block chosen at random.", "",
             "### Null control with harmless extra columns", "",
             "Nothing planted; the extra columns (text block or batch column, random covariate, run column) "
             "have no effect. `any addition`: some effect added. `detected`: some effect test of the family "
             "rejects (the gate's false alarm). `outlier flagged`: some run left out.", "",
             ]
    table = []
    null_designs = [(k, Scenario(x, f, "none", 0.0)) for k, (x, f) in plain.items()] + \
        [(k, Scenario(x, f, "none", 0.0, blocks=b)) for k, (x, f, b) in blocked.items()]
    for name, sc in null_designs:
        new = [trial(sc, 20_000 + s) for s in range(n_null)]
        old = [trial(sc, 20_000 + s, column_tests=False, outlier_tests=False) for s in range(n_null)]
        row = (name, _rate(o.n_added > 0 for o in new), _rate(o.n_added > 0 for o in old),
               _rate(o.detected for o in new), _rate(o.detected for o in old), _rate(len(o.outliers) > 0 for o in new),
               n_null)
        table.append(row)
        print(f"null {name}: {row[1:]}", flush=True)
    lines += _table(["design", "any addition, with the new tests", "any addition, without", "detected, with",
                     "detected, without", "outlier flagged", "N"], table)
    lines += ["", "### Block shift in blocked designs", "",
              "`first`: the block is the first effect added; `run listed`: of those, the share whose effect record "
              "lists the run column (run-order drift) as correlated, among data sets where the run column's "
              "canonical correlation with the block columns after the base model is at least 0.5 (the "
              "`corr_min` at which candidates are tested against each other; `run-block corr.` is its median). "
              "Rows 'run column not declared': `run` is present but not given as `--order-column`, so it is "
              "skipped as a column that only numbers the rows (the default) and no drift candidate competes; "
              "the block's record still lists it as correlated (with both conditional p values and a note that "
              "it was not a candidate), and `run listed` counts those records. "
              "`oracle power` (an oracle knows the noise-free mean and sigma; rsm.diagnose.simulate."
              "conditional_power, "
              "exact noncentral F on each data set's own block and run columns, averaged over the data sets): "
              "where the drift competes, the power of the block's partial F test given the drift at alpha - the "
              "block can be added first only if that test rejects (else it is ambiguous with the drift or the "
              "drift dominates), so no rule that names the block on evidence can exceed it (taken as 1 on data "
              "sets where the run-block correlation is below `corr_min`, where the test is not made); rows "
              "'not declared': the power of the block's partial F test at the selection's first Holm step "
              "(alpha / m, m the tests in the selection's family), which the block needs when it has the "
              "smallest p value.",
              ""]
    table = []
    for name, (x, f, b) in blocked.items():
        for basis, snr in (("lacking", 1.0), ("lacking", 2.0), ("raw", 2.0)):
            sc = Scenario(x, f, "block", snr, snr_basis=basis, blocks=b)
            key = expected_key(sc, [g.name for g in f])
            t0 = time.perf_counter()
            outs = [trial(sc, 30_000 + s) for s in range(n)]
            if basis == "lacking":
                timing.append((name, "block (blocked)", snr, 1000 * (time.perf_counter() - t0) / n))
            listed = [any(k.startswith("run_order:run (linear") for k in o.correlated) for o in outs
                      if o.first == key and o.run_block_corr >= CORR_MIN]
            oracle = [conditional_power(sc, 30_000 + s, key, DRIFT) if o.run_block_corr >= CORR_MIN else 1.0
                      for s, o in enumerate(outs)]
            row = (name, f"{snr:g}", basis, _rate(o.first == key for o in outs), _rate(key in o.ambiguous for o in outs),
                   _rate(o.first not in ("", key) for o in outs), f"{np.mean(oracle):.3f} (block given drift)",
                   _rate(listed), f"{np.median([o.run_block_corr for o in outs]):.3f}", n)
            table.append(row)
            print(f"blocked {name} {basis} SNR {snr:g}: {row[3:]}", flush=True)
        # the default: the run column present but not declared, so skipped as a row number
        for snr in (1.0, 2.0):
            sc = Scenario(x, f, "block", snr, blocks=b)
            key = expected_key(sc, [g.name for g in f])
            outs = [trial(sc, 30_000 + s, order_column=None) for s in range(n)]
            oracle = [conditional_power(sc, 30_000 + s, key, order_column=None, family=True) for s in range(n)]
            listed = ["covariate:run" in o.correlated for o in outs if o.first == key and o.run_block_corr >= CORR_MIN]
            row = (name, f"{snr:g}", "lacking, run column not declared (skipped)", _rate(o.first == key for o in outs),
                   _rate(key in o.ambiguous for o in outs), _rate(o.first not in ("", key) for o in outs),
                   f"{np.mean(oracle):.3f} (first Holm step)", _rate(listed),
                   f"{np.median([o.run_block_corr for o in outs]):.3f}", n)
            table.append(row)
            print(f"blocked {name} undeclared run SNR {snr:g}: {row[3:]}", flush=True)
    lines += _table(["design", "SNR", "basis", "first", "ambiguous", "wrong", "oracle power", "run listed",
                     "run-block corr.", "N"], table)
    lines += ["", "### A planted covariate beside a correlated harmless one", "",
              "`aux` is planted at SNR 2 (lacking basis); `aux2` has sample correlation r with it and no effect. "
              "`aux2 listed`: of the data sets where aux is first, the share whose record lists aux2 as correlated. "
              "`oracle power`: exact power (noncentral F, on each data set's own columns) of the partial F test "
              "of aux given aux2 at alpha, averaged over the data sets: aux can be added first only if it rejects "
              "(the two are correlated well above `corr_min` after the base model), so no rule that names aux "
              "on evidence can exceed it.",
              ""]
    table = []
    for name, (x, f) in plain.items():
        for r in (0.6, 0.75, 0.9):
            sc = Scenario(x, f, "covariate", 2.0, aux_corr=r)
            outs = [trial(sc, 40_000 + s) for s in range(n)]
            oracle = [conditional_power(sc, 40_000 + s, "covariate:aux", "covariate:aux2") for s in range(n)]
            row = (name, f"{r:g}", _rate(o.first == "covariate:aux" for o in outs),
                   _rate(o.first == "covariate:aux2" for o in outs), _rate(bool(o.ambiguous) for o in outs),
                   f"{np.mean(oracle):.3f}",
                   _rate("covariate:aux2" in o.correlated for o in outs if o.first == "covariate:aux"), n)
            table.append(row)
            print(f"correlated {name} r {r:g}: {row[2:]}", flush=True)
    lines += _table(["design", "r", "aux first", "aux2 first", "ambiguous", "oracle power (aux given aux2)",
                     "aux2 listed", "N"], table)
    lines += ["", "### One outlying run", "",
              "One run, chosen at random, shifted by a uniform draw in [5, 8] noise sd (random sign). `found`: the "
              "shifted run is in `outliers`; `power`: the exact power of its test at the family's first Holm "
              "step (noncentral t, averaged over runs and shifts; family size m in brackets) - the most any "
              "run-wise test in this family can find. `others flagged`: some other run left out too. "
              f"{n_outlier} data sets per cell (seeds 50000 + i, so a smaller N reads the first of them): the "
              "CCD's planted-first rates lie near the 90% line, where 200 data sets leave a binomial sd of 2.1 "
              "points.", "",
              ]
    table = []
    for name, (x, f) in plain.items():
        kinds = ("none", "a2b", "cube", "covariate", "drift", "block") if name.startswith("bao") else \
            ("none", "covariate", "drift", "block")
        power, m = outlier_power(Scenario(x, f, "none", 0.0))
        for kind in kinds:
            sc = Scenario(x, f, kind, 2.0, outlier_sd=(5.0, 8.0))
            key = expected_key(sc, NAMES)
            outs = [trial(sc, 50_000 + s) for s in range(n_outlier)]
            row = (name, kind, _rate(o.n_added == 0 for o in outs), _rate(not o.term_or_transform_added for o in outs),
                   _rate(o.first == key for o in outs) if key else "-", _rate(o.shifted_row in o.outliers for o in outs),
                   f"{power:.3f} (m {m})" if kind == "none" else "-",
                   _rate(bool(set(o.outliers) - {o.shifted_row}) for o in outs), n_outlier)
            table.append(row)
            print(f"outlier {name} {kind}: {row[2:]}", flush=True)
    lines += _table(["design", "planted (SNR 2)", "nothing added", "no term or transform added", "planted first",
                     "found", "power", "others flagged", "N"], table)
    return lines


def _table(columns, rows) -> list[str]:
    return markdown_table(rows, columns).splitlines()


if __name__ == "__main__":
    sys.exit(main())
