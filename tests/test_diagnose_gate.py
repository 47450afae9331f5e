"""The detection gate of rsm diagnose (issue 15): effects outside the factor space are tested in the
gate, a dominant candidate is added rather than called ambiguous, and an outlying run is a finding
of its own. Fast checks of the pieces against statsmodels; the seeded acceptance at reduced counts
is marked slow (full counts: `make bench BENCH=diagnose`, reports/diagnose_rates.md)."""
import json
from functools import lru_cache

import numpy as np
import pandas as pd
import pytest
import statsmodels.api as sm
from pydoe import bbdesign, ccdesign
from statsmodels.stats.multitest import multipletests

from rsm.cli import main
from rsm.diagnose import SelectConfig, build_diagnosis_problem, run
from rsm.diagnose.attribute import CandidatePack, conditional_p, score_candidates
from rsm.diagnose.detect import PLAIN_SHARE, candidate_tests, detection_family, run_deleted_f, studentised_residuals
from rsm.diagnose.linalg import hat_diagonal, orthonormal_basis, residualise
from rsm.diagnose.simulate import (Scenario, blocked_design, clopper_pearson, conditional_power, draw_truth,
                                   expected_key, lacking_part, make_dataset, trial)
from rsm.factors import Factor
from rsm.reference import read_table
from rsm.terms import model_matrix, model_terms

CODED = (Factor("x1", -1, 1), Factor("x2", -1, 1), Factor("x3", -1, 1))


def _coded(k):
    return tuple(Factor(f"x{i + 1}", -1, 1) for i in range(k))


def bao2024_design():
    runs = read_table("table6_runs.csv")
    factors = (Factor("x1", 0, 90), Factor("x2", 0, 10), Factor("x3", 0, 3.14))
    x = runs[["angle_deg", "pull_mm_s", "twist_rad_s"]].to_numpy(float)
    return np.column_stack([f.code(x[:, j]) for j, f in enumerate(factors)]), factors


def _quadratic_data(x, seed, sigma=1.0):
    rng = np.random.default_rng(seed)
    X0 = model_matrix(x, model_terms(x.shape[1], "quadratic"))
    return X0, X0 @ np.concatenate([[30.0], rng.standard_normal(X0.shape[1] - 1)]) + sigma * rng.standard_normal(len(x))


def test_studentised_residuals_are_statsmodels_outlier_test():
    x, _ = bao2024_design()
    X0, y = _quadratic_data(x, 1)
    y[7] += 6.0
    t, p, df = studentised_residuals(y, X0)
    ref = sm.OLS(y, X0).fit().outlier_test(method="bonf")
    assert np.allclose(t, ref[:, 0]) and np.allclose(np.minimum(p * len(y), 1), ref[:, 2])
    assert df == len(y) - X0.shape[1] - 1


def test_conditional_p_is_the_partial_t_test_of_one_candidate_given_the_other():
    sc = Scenario(ccdesign(3), CODED, "block", 2.0, blocks=blocked_design(ccdesign(3), 2, seed=0))
    rng = np.random.default_rng(3)
    df = make_dataset(sc, draw_truth(sc, rng), rng)
    prob = build_diagnosis_problem(df, list(CODED), "y", order_column="run")
    pack = CandidatePack.build(prob.candidates)
    scores = score_candidates(prob.y, prob.X0, pack, np.ones(len(prob.candidates), bool), None, False)
    keys = [c.key for c in prob.candidates]
    b, r = keys.index("block:block"), keys.index("run_order:run (linear drift)")
    fit = sm.OLS(prob.y, np.hstack([prob.X0, prob.candidates[b].columns, prob.candidates[r].columns])).fit()
    assert conditional_p(scores, b, r) == pytest.approx(fit.pvalues[-2], rel=1e-8)
    assert conditional_p(scores, r, b) == pytest.approx(fit.pvalues[-1], rel=1e-8)


def test_the_gate_is_one_holm_family_of_effect_tests_and_one_test_per_run():
    x, _ = bao2024_design()
    X0, y = _quadratic_data(x, 2)
    n = len(y)
    rng = np.random.default_rng(2)
    df = pd.DataFrame(x, columns=["x1", "x2", "x3"])
    df["aux"], df["batch"], df["run"], df["y"] = rng.normal(size=n), ["a", "b"] * (n // 2), rng.permutation(n) + 1, y
    prob = build_diagnosis_problem(df, list(CODED), "y", order_column="run")
    tests, outliers, keep, m = detection_family(prob.y, prob.X0, prob.x_coded, prob.order, prob.candidates)
    effect = [t for t in tests if t.name != "outlier"]
    names = {t.name for t in effect}
    assert {"partial_f[covariate:aux]", "partial_f[block:batch]", "partial_f[run_order:run (linear drift)]",
            "reset", "breusch_pagan", "run_order_autocorrelation"} <= names
    assert m == len(effect) + n
    p_runs = studentised_residuals(prob.y, prob.X0)[1]
    adj = multipletests(np.concatenate([[t.p for t in effect], p_runs]), method="holm")[1]
    assert np.allclose([t.p_adjusted for t in effect], adj[: len(effect)])
    assert outliers == () and keep.all()


def test_a_candidates_f_with_one_run_left_out_is_statsmodels_f_test_on_the_other_runs():
    x, _ = bao2024_design()
    X0, y = _quadratic_data(x, 4)
    Z = np.random.default_rng(4).normal(size=(len(y), 2))
    Q = orthonormal_basis(X0)
    f_i, df2 = run_deleted_f(residualise(Q, y[:, None])[:, 0], Q, orthonormal_basis(residualise(Q, Z)),
                             len(y) - X0.shape[1] - 2)
    for i in (0, 7, 35):
        rows = np.arange(len(y)) != i
        full = sm.OLS(y[rows], np.hstack([X0[rows], Z[rows]])).fit()
        f, _, dfs = full.compare_f_test(sm.OLS(y[rows], X0[rows]).fit())
        assert f_i[i] == pytest.approx(f, rel=1e-9) and df2 == full.df_resid


def test_a_typo_a_billion_times_the_noise_gets_the_left_out_statistics_of_a_refit_without_it():
    # the RSS-minus-r_i^2/(1-h_i) shortcut cancels when one run carries nearly all of the RSS
    x, _ = bao2024_design()
    X0, y = _quadratic_data(x, 1)
    y[7] += 1e9
    Z = np.random.default_rng(0).normal(size=(len(y), 1))
    rows = np.arange(len(y)) != 7
    without = sm.OLS(y[rows], X0[rows]).fit()
    t, _, _ = studentised_residuals(y, X0)
    assert t[7] == pytest.approx(sm.OLS(y, X0).fit().outlier_test()[7, 0], rel=1e-6)
    Q = orthonormal_basis(X0)
    f_i, _ = run_deleted_f(residualise(Q, y[:, None])[:, 0], Q, orthonormal_basis(residualise(Q, Z)),
                           len(y) - X0.shape[1] - 1)
    assert f_i[7] == pytest.approx(sm.OLS(y[rows], np.hstack([X0, Z])[rows]).fit().compare_f_test(without)[0],
                                   rel=1e-6)


def test_a_candidates_p_is_the_weighted_bonferroni_of_all_runs_and_each_run_left_out():
    x, _ = bao2024_design()
    X0, y = _quadratic_data(x, 5)
    n = len(y)
    df = pd.DataFrame(x, columns=["x1", "x2", "x3"])
    df["aux"], df["y"] = np.random.default_rng(5).normal(size=n), y
    prob = build_diagnosis_problem(df, list(CODED), "y")
    (test,) = [t for t in candidate_tests(prob.y, prob.X0, prob.candidates) if t.name == "partial_f[covariate:aux]"]
    aux = np.column_stack([np.ones(n), df["aux"]])
    p_all = sm.OLS(y, np.hstack([X0, aux[:, 1:]])).fit().compare_f_test(sm.OLS(y, X0).fit())[1]
    p_left = [sm.OLS(y[r], np.hstack([X0, aux[:, 1:]])[r]).fit().compare_f_test(sm.OLS(y[r], X0[r]).fit())[1]
              for r in (np.arange(n) != i for i in range(n))]
    assert test.p == pytest.approx(min(1.0, p_all / PLAIN_SHARE, n * min(p_left) / (1 - PLAIN_SHARE)), rel=1e-8)


def _outlier_cell_on_the_ccd(kind, seed):
    """The bench's data set ``seed`` of the one-outlying-run cell on the 22-run CCD, diagnosed:
    (diagnosis, the generator's details: the shifted row)."""
    sc = Scenario(ccdesign(3), CODED, kind, 2.0, outlier_sd=(5.0, 8.0))
    rng = np.random.default_rng(seed)
    details = {}
    df = make_dataset(sc, draw_truth(sc, rng), rng, details=details)
    diag, _ = run(build_diagnosis_problem(df, list(CODED), "y", order_column="run"), SelectConfig())
    return diag, details


def test_a_bad_run_that_masks_a_planted_covariate_on_a_22_run_ccd_is_left_out_and_the_covariate_added():
    # bench data set 50_005 of the outlier cell: run 20 shifted by -7.9 sd hides behind the covariate's
    # lack of fit (the base model's largest studentised residual is run 4's), and it hides the covariate
    # from the selection; before the second look fell back on the family's finding, nothing was added
    diag, details = _outlier_cell_on_the_ccd("covariate", 50_005)
    assert details["shifted_row"] == 19
    assert [e.key for e in diag.effects] == ["covariate:aux"]
    assert [(o.run, o.note) for o in diag.outliers] == [(20, "covariate aux")]


def test_a_bad_run_is_looked_for_with_the_familys_drift_when_the_selection_would_first_take_a_covariate():
    # bench data set 50_160 of the outlier cell (drift planted): with run 12 (-7.8 sd) in the data
    # the selection's first is the harmless covariate aux, the family's finding the drift; with the
    # drift in the model run 12 is the most outlying run by far, and without it the drift is added
    diag, details = _outlier_cell_on_the_ccd("drift", 50_160)
    assert details["shifted_row"] == 11
    assert [e.key for e in diag.effects] == ["run_order:run (linear drift)"]
    assert [(o.run, o.note) for o in diag.outliers] == [(12, "run_order run (linear drift)")]
    assert "outlying run(s) 12 (externally" not in diag.conclusion and "run(s) 12 stand out once" in diag.conclusion


def test_a_block_shift_hidden_in_pure_error_is_seen_by_its_partial_f_test():
    # centre points split across the blocks: the shift inflates pure error, so lack of fit cannot see it
    x = ccdesign(3)
    blocks = blocked_design(x, 2, seed=0)
    sc = Scenario(x, CODED, "block", 3.0, blocks=blocks)
    rng = np.random.default_rng(5)
    df = make_dataset(sc, draw_truth(sc, rng), rng)
    diag, _ = run(build_diagnosis_problem(df, list(CODED), "y", order_column="run"), SelectConfig())
    tests = {t.name: t for t in diag.tests}
    assert tests["lack_of_fit"].p_adjusted > 0.05
    assert tests["partial_f[block:block]"].p_adjusted < 0.05 and diag.detected


def test_a_dominant_block_is_added_and_the_run_column_recorded_as_correlated(tmp_path):
    x = ccdesign(3)
    sc = Scenario(x, CODED, "block", 3.0, blocks=blocked_design(x, 2, seed=0))
    rng = np.random.default_rng(11)
    data = tmp_path / "blocked.csv"
    make_dataset(sc, draw_truth(sc, rng), rng).to_csv(data, index=False)
    out = tmp_path / "d.json"
    assert main(["diagnose", str(data), "--factors", "x1,x2,x3", "--response", "y", "--order-column", "run",
                 "--range", "x1=-1:1", "--range", "x2=-1:1", "--range", "x3=-1:1", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["effects"][0]["kind"] == "block" and doc["ambiguous"] == []
    corr = {c["label"]: c for c in doc["effects"][0]["correlated"]}
    run_ = corr["run (linear drift)"]
    assert run_["correlation"] > 0.5
    assert run_["p_effect_given_other"] < 0.05 <= run_["p_other_given_effect"]


def test_a_column_that_numbers_the_rows_is_skipped_unless_listed_as_a_covariate(tmp_path):
    x = ccdesign(3)
    X0, y = _quadratic_data(x, 4)
    df = pd.DataFrame(x, columns=["x1", "x2", "x3"])
    df["row"], df["y"] = np.arange(1, len(x) + 1), y
    skipped = {s.label: s.reason for s in run(build_diagnosis_problem(df, list(CODED), "y"), SelectConfig())[0].skipped}
    assert "numbers the rows" in skipped["row"] and "--covariate" in skipped["row"]
    keys = {c.key: c.skip_reason for c in build_diagnosis_problem(df, list(CODED), "y", covariates=["row"]).candidates}
    assert keys["covariate:row"] is None
    path = tmp_path / "d.csv"
    df.to_csv(path, index=False)
    out = tmp_path / "d.json"
    assert main(["diagnose", str(path), "--factors", "x1,x2,x3", "--response", "y", "--covariate", "row",
                 "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert any(c.get("column") == "row" and c["kind"] == "covariate" for c in doc["candidates"])


def test_an_outlying_run_is_reported_and_left_out_not_explained_by_a_term(tmp_path):
    x, _ = bao2024_design()
    X0, y = _quadratic_data(x, 6)
    y[20] += 9.0
    df = pd.DataFrame(x, columns=["x1", "x2", "x3"])
    df["y"] = y
    path = tmp_path / "d.csv"
    df.to_csv(path, index=False)
    out, rep = tmp_path / "d.json", tmp_path / "rep"
    assert main(["diagnose", str(path), "--factors", "x1,x2,x3", "--response", "y", "--json", str(out),
                 "--report-dir", str(rep)]) == 0
    doc = json.loads(out.read_text())
    assert [o["run"] for o in doc["outliers"]] == [21]
    assert set(doc["outliers"][0]) >= {"run", "studentized_residual", "p_adjusted"}
    assert doc["outliers"][0]["p_adjusted"] < 0.05 and doc["n_runs_used"] == len(y) - 1
    assert doc["effects"] == []
    assert "### Outlying runs" in (rep / "diagnose.md").read_text()


# --- seeded acceptance at reduced counts (full counts in the bench) --------------------------------

N_BLOCKED = 40
N_NULL = 100
N_OUTLIER = 50
BLOCKED = {"ccd4_4blocks": (lambda: ccdesign(4), 4), "bbd4_3blocks": (lambda: bbdesign(4), 3),
           "ccd3_2blocks": (lambda: ccdesign(3), 2), "bbd3_2blocks": (lambda: bbdesign(3, center=6), 2)}
# cells held to acceptance 1 here (the bench has every blocked design, the Box-Behnken ones short)
BLOCK_CELLS = ("ccd4_4blocks", "ccd3_2blocks")


def rate(flags):
    flags = list(flags)
    k, n = int(np.sum(flags)), len(flags)
    return k / n, clopper_pearson(k, n)


@lru_cache(maxsize=None)
def blocked_scenario(name, kind="block", snr=2.0):
    make, b = BLOCKED[name]
    x = make()
    return Scenario(x, _coded(x.shape[1]), kind, snr, blocks=blocked_design(x, b, seed=0))


# name -> measured shortfall (strict xfail). In the 22-run CCD in two blocks the run column, declared as
# the order column, has canonical correlation 0.92 with the block after the quadratic: the step and a
# linear drift differ only by the 15% of the shift the drift cannot follow, so the block's F test given
# the drift has exact power 0.888 at SNR 2 (the bench's oracle column, on each data set's own columns),
# and the block can be named first only where it rejects; in about one data set in ten neither is
# significant given the other (ambiguous). Undeclared (the default), the run column is skipped and the
# block is first in 100%.
BLOCK_SHORT: dict = {"ccd3_2blocks": "block first 0.900 of 40 here, 0.875 of 200 in the bench (bound 0.888)"}


@pytest.mark.slow
@pytest.mark.parametrize("name", BLOCK_CELLS)
def test_a_block_shift_at_snr_2_is_named_first_with_the_run_column_as_correlated(name, request):
    if name in BLOCK_SHORT:
        request.applymarker(pytest.mark.xfail(strict=True, reason=BLOCK_SHORT[name]))
    sc = blocked_scenario(name)
    key = expected_key(sc, [f.name for f in sc.factors])
    outs = [trial(sc, 30_000 + s) for s in range(N_BLOCKED)]
    first = [o for o in outs if o.first == key]
    assert all("run_order:run (linear drift)" in o.correlated for o in first if o.run_block_corr >= 0.5)
    r, (lo, hi) = rate(o.first == key for o in outs)
    assert r >= 0.95, f"{name}: block first {r:.3f} ({lo:.3f}-{hi:.3f})"


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ccd3_2blocks", "bbd3_2blocks"])
def test_with_the_run_column_declared_the_block_is_named_first_no_more_often_than_its_test_given_the_drift_rejects(
        name):
    # on two blocks the drift nearly spans the block's column: naming the block needs its F test given
    # the drift to reject, so its rate is bounded by that test's exact power (an oracle on the true mean)
    sc = blocked_scenario(name)
    outs = [trial(sc, 30_000 + s) for s in range(N_BLOCKED)]
    bound = np.mean([conditional_power(sc, 30_000 + s, "block:block", "run_order:run (linear drift)")
                     if o.run_block_corr >= SelectConfig().corr_min else 1.0 for s, o in enumerate(outs)])
    r, (lo, hi) = rate(o.first == "block:block" for o in outs)
    assert lo <= bound < 0.95, f"{name}: block first {r:.3f} ({lo:.3f}-{hi:.3f}), oracle bound {bound:.3f}"


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ccd3_2blocks", "bbd3_2blocks"])
def test_with_the_row_number_column_undeclared_a_two_day_block_shift_is_named_first(name):
    # the case: a CCD run on two days, the day a text column, the usual column numbering the rows;
    # and an 18-run Box-Behnken design, where a cross-validation fold keeps 5 residual df
    sc = blocked_scenario(name)
    outs = [trial(sc, 30_000 + s, order_column=None) for s in range(N_BLOCKED)]
    r, (lo, hi) = rate(o.first == "block:block" for o in outs)
    assert r >= 0.95, f"block first {r:.3f} ({lo:.3f}-{hi:.3f})"
    # the skipped row column is not a candidate, but the block's record says the two go together
    assert all("covariate:run" in o.correlated for o in outs if o.first == "block:block" and o.run_block_corr >= 0.5)


def test_a_skipped_row_number_column_is_listed_as_correlated_with_the_block_by_the_partial_f_tests_of_statsmodels(
        tmp_path):
    sc = blocked_scenario("ccd3_2blocks")
    rng = np.random.default_rng(30_001)
    df = make_dataset(sc, draw_truth(sc, rng), rng)
    data = tmp_path / "blocked.csv"
    df.to_csv(data, index=False)
    out = tmp_path / "d.json"
    assert main(["diagnose", str(data), "--factors", "x1,x2,x3", "--response", "y", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert any(s["label"] == "run" for s in doc["skipped"])                 # not a candidate
    block = doc["effects"][0]
    assert block["label"] == "block"
    (row,) = [c for c in block["correlated"] if c["label"] == "run"]
    assert "--order-column" in row["note"]
    # the same numbers from statsmodels: nested OLS fits with and without each column
    x = df[["x1", "x2", "x3"]].to_numpy(float)
    X0 = model_matrix(x, model_terms(3, "quadratic"))
    b = (df["block"] == "B2").to_numpy(float)[:, None]
    r = df["run"].to_numpy(float)[:, None]
    y = df["y"].to_numpy(float)
    fit = lambda *cols: sm.OLS(y, np.hstack((X0,) + cols)).fit()  # noqa: E731
    assert row["p_effect_given_other"] == pytest.approx(fit(r, b).compare_f_test(fit(r))[1], rel=1e-9)
    assert row["p_other_given_effect"] == pytest.approx(fit(b, r).compare_f_test(fit(b))[1], rel=1e-9)
    Q = np.linalg.qr(X0)[0]
    rb, rr = b[:, 0] - Q @ (Q.T @ b[:, 0]), r[:, 0] - Q @ (Q.T @ r[:, 0])
    assert row["correlation"] == pytest.approx(abs(rb @ rr) / np.linalg.norm(rb) / np.linalg.norm(rr), rel=1e-9)
    assert row["correlation"] > 0.9


def test_a_declared_order_column_is_not_listed_as_a_skipped_row_number():
    sc = blocked_scenario("ccd3_2blocks")
    o = trial(sc, 30_001)                       # run given as the order column: a drift candidate
    assert "covariate:run" not in o.correlated


@pytest.mark.slow
def test_a_planted_covariate_beside_a_correlated_harmless_one_is_first():
    x, f = bao2024_design()
    sc = Scenario(x, f, "covariate", 2.0, aux_corr=0.9)
    outs = [trial(sc, 40_000 + s) for s in range(N_BLOCKED)]
    r, (lo, hi) = rate(o.first == "covariate:aux" for o in outs)
    assert r >= 0.90, f"aux first {r:.3f} ({lo:.3f}-{hi:.3f})"
    assert all("covariate:aux2" in o.correlated for o in outs if o.first == "covariate:aux")


@pytest.mark.slow
@pytest.mark.parametrize("design", ["bao2024", "ccd3_2blocks"])
@pytest.mark.parametrize("new_tests", [True, False])
def test_null_control_with_harmless_extra_columns_with_and_without_the_new_tests(design, new_tests):
    if design == "bao2024":
        x, f = bao2024_design()
        sc = Scenario(x, f, "none", 0.0)
    else:
        sc = blocked_scenario(design, "none", 0.0)
    outs = [trial(sc, 20_000 + s, column_tests=new_tests, outlier_tests=new_tests) for s in range(N_NULL)]
    r, (lo, hi) = rate(o.n_added > 0 for o in outs)
    assert r <= 0.05, f"{design} (new tests {new_tests}): any addition {r:.3f} ({lo:.3f}-{hi:.3f})"
    d, (lo, hi) = rate(o.detected for o in outs)
    assert lo <= 0.05, f"gate false alarm {d:.3f} ({lo:.3f}-{hi:.3f}) is above alpha"


def _outlier_power(sc):
    rng = np.random.default_rng(0)
    df = make_dataset(sc, draw_truth(sc, rng), rng)
    prob = build_diagnosis_problem(df, list(sc.factors), "y", order_column="run")
    m = detection_family(prob.y, prob.X0, prob.x_coded, prob.order, prob.candidates)[3]
    from scipy import stats
    h, dof = hat_diagonal(prob.X0), len(prob.y) - prob.X0.shape[1] - 1
    crit = stats.t.isf(0.05 / (2 * m), dof)
    return float(np.mean([np.mean(stats.nct.sf(crit, dof, d * np.sqrt(1 - h))) for d in np.linspace(5, 8, 31)]))


@pytest.mark.slow
def test_one_outlying_run_adds_nothing_and_is_found_as_often_as_its_test_can():
    x, f = bao2024_design()
    sc = Scenario(x, f, "none", 0.0, outlier_sd=(5.0, 8.0))
    outs = [trial(sc, 50_000 + s) for s in range(N_OUTLIER)]
    kept_clean, _ = rate(not o.term_or_transform_added for o in outs)
    assert kept_clean >= 0.95
    k = sum(o.shifted_row in o.outliers for o in outs)
    lo, hi = clopper_pearson(k, N_OUTLIER)
    assert lo <= _outlier_power(sc) <= hi  # the exact power of the family's first Holm step


@pytest.mark.slow
def test_with_an_outlying_run_a_planted_covariate_is_still_first():
    x, f = bao2024_design()
    sc = Scenario(x, f, "covariate", 2.0, outlier_sd=(5.0, 8.0))
    outs = [trial(sc, 50_000 + s) for s in range(N_OUTLIER)]
    r, (lo, hi) = rate(o.first == "covariate:aux" for o in outs)
    assert r >= 0.90, f"planted first {r:.3f} ({lo:.3f}-{hi:.3f})"


def test_the_blocked_generator_plants_the_lacking_part_at_the_asked_snr_and_numbers_rows_in_run_order():
    sc = blocked_scenario("bbd4_3blocks", "block", 2.5)
    rng = np.random.default_rng(8)
    df, mean = make_dataset(sc, draw_truth(sc, rng), rng, with_mean=True)
    x = np.column_stack([df[f"x{i + 1}"] for i in range(4)])
    assert np.sqrt(np.mean(lacking_part(x, mean) ** 2)) == pytest.approx(2.5, rel=1e-9)
    assert list(df["run"]) == list(range(1, len(df) + 1))
    assert list(df["block"]) == sorted(df["block"])               # blocks one after another
    assert sorted(df["block"].value_counts()) == [9, 9, 9]
    centre = np.all(np.abs(x) < 1e-12, axis=1)
    assert set(df["block"][centre]) == {"B1", "B2", "B3"}          # centre points split across the blocks


def test_run_order_autocorrelation_is_the_f_form_of_statsmodels_breusch_godfrey():
    # the LM form (n R^2 against chi-square 1) rejected about 10% of null data sets at 5% here
    from statsmodels.stats.diagnostic import acorr_breusch_godfrey
    from rsm.diagnose.detect import omnibus_tests
    x, _ = bao2024_design()
    X0, y = _quadratic_data(x, 9)
    order = np.random.default_rng(9).permutation(len(y)) + 1.0
    t = next(t for t in omnibus_tests(y, X0, x, order) if t.name == "run_order_autocorrelation")
    idx = np.argsort(order)
    _, _, f, p = acorr_breusch_godfrey(sm.OLS(y[idx], X0[idx]).fit(), nlags=1, result_object=False)
    assert t.statistic == pytest.approx(f, rel=1e-8) and t.p == pytest.approx(p, rel=1e-8)


def test_runs_that_did_not_finish_are_left_out_and_runs_keep_their_numbers(tmp_path, capsys):
    """rsm run's results: rows whose status is not ok have no response; diagnose leaves them out,
    as rsm fit does, and an outlier is named by its run number in the file, not its row among the rest."""
    x, _ = bao2024_design()
    X0, y = _quadratic_data(x, 6)
    y[20] += 9.0
    df = pd.DataFrame(x, columns=["x1", "x2", "x3"])
    df["y"] = y
    df.insert(0, "run", np.arange(1, len(y) + 1))
    df["status"] = "ok"
    df.loc[[2, 5], "status"] = "no_separation"
    df.loc[[2, 5], "y"] = np.nan
    path = tmp_path / "d.csv"
    df.to_csv(path, index=False)
    out = tmp_path / "d.json"
    assert main(["diagnose", str(path), "--factors", "x1,x2,x3", "--response", "y", "--exclude", "run", "status",
                 "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["left_out_runs"] == [{"run": 3, "status": "no_separation"}, {"run": 6, "status": "no_separation"}]
    assert [o["run"] for o in doc["outliers"]] == [21] and doc["n_runs_used"] == len(y) - 3
    assert "leaving out 2 run(s) whose status is not ok: 3, 6" in capsys.readouterr().err
