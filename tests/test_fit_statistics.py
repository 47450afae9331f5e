"""The fitting is right beyond the paper: coefficient recovery, CI coverage, Type III sums of
squares as drop-one refits, lack of fit, reduction and Box-Cox."""
import numpy as np
import pytest
from scipy import stats

from rsm.designs import make_design, preset_design
from rsm.factors import Factor
from rsm.fit.ols import backward_eliminate, fit_response
from rsm.terms import is_hierarchical, model_matrix, model_terms, required_by

THREE = [Factor("a_mm", 0, 90), Factor("b_s", 0, 10), Factor("c_N", 0, 3.14)]


def _designs():
    return {"bao2024": preset_design("bao2024").table[["angle_deg", "pull_mm_s", "twist_rad_s"]].to_numpy(float),
            "ccd": make_design("ccd", THREE, center=6).table[["a_mm", "b_s", "c_N"]].to_numpy(float),
            "box-behnken": make_design("box-behnken", THREE, center=3).table[["a_mm", "b_s", "c_N"]].to_numpy(float)}


TRUE_CODED = np.array([10.0, -2.5, 2.7, -1.1, -3.7, 0.2, 0.7, 5.6, -1.1, -0.2])


def _y(x, beta=TRUE_CODED):
    coded = np.column_stack([f.code(x[:, j]) for j, f in enumerate(THREE)])
    return model_matrix(coded, model_terms(3, "quadratic")) @ beta


@pytest.mark.parametrize("name", ["bao2024", "ccd", "box-behnken"])
def test_noise_free_data_recover_the_coefficients(name):
    x = _designs()[name]
    fit = fit_response(x, _y(x), THREE, model_terms(3, "quadratic"))
    est = np.array([c.estimate for c in fit.coded])
    np.testing.assert_allclose(est, TRUE_CODED, rtol=1e-9, atol=1e-9 * np.abs(TRUE_CODED).max())


def test_actual_unit_coefficients_predict_the_same_as_coded():
    x = _designs()["ccd"]
    rng = np.random.default_rng(1)
    y = _y(x) + rng.normal(0, 0.5, len(x))
    fit = fit_response(x, y, THREE, model_terms(3, "quadratic"))
    beta_actual = np.array([c.estimate for c in fit.actual])
    np.testing.assert_allclose(model_matrix(x, model_terms(3, "quadratic")) @ beta_actual,
                               fit.diagnostics.predicted, rtol=1e-10)


@pytest.mark.parametrize("name", ["bao2024", "ccd"])
def test_95_percent_intervals_cover_the_true_coefficients_95_percent_of_the_time(name):
    x = _designs()[name]
    rng = np.random.default_rng(20261213)
    reps, hits, total = 200, 0, 0
    for _ in range(reps):
        fit = fit_response(x, _y(x) + rng.normal(0, 1.0, len(x)), THREE, model_terms(3, "quadratic"))
        lo = np.array([c.ci_low for c in fit.coded])
        hi = np.array([c.ci_high for c in fit.coded])
        hits += int(np.sum((lo <= TRUE_CODED) & (TRUE_CODED <= hi)))
        total += len(TRUE_CODED)
    # coefficients within a replication are correlated, so use a conservative effective sample size:
    # the replications only (one binomial draw per replication), two-sided 99.9% acceptance band
    lo_ok, hi_ok = stats.binom.ppf([0.0005, 0.9995], reps, 0.95) / reps
    assert lo_ok <= hits / total <= hi_ok, hits / total


def test_type3_sum_of_squares_equals_the_rss_increase_when_the_term_alone_is_dropped():
    x = _designs()["bao2024"]
    rng = np.random.default_rng(7)
    y = _y(x) + rng.normal(0, 1.5, len(x))
    terms = model_terms(3, "quadratic")
    fit = fit_response(x, y, THREE, terms)
    coded = np.column_stack([f.code(x[:, j]) for j, f in enumerate(THREE)])
    rss = lambda X: float(np.sum((y - X @ np.linalg.lstsq(X, y, rcond=None)[0]) ** 2))  # noqa: E731
    full = rss(model_matrix(coded, terms))
    for term in terms:
        reduced = rss(model_matrix(coded, [t for t in terms if t != term]))
        row = next(r for r in fit.anova if r.term == term)
        assert row.sum_sq == pytest.approx(reduced - full, rel=1e-9)


def test_lack_of_fit_appears_with_replicates_and_splits_the_residual():
    x = _designs()["ccd"]
    y = _y(x) + 3.0 * (THREE[0].code(x[:, 0]) ** 3) + np.random.default_rng(5).normal(0, 0.3, len(x))
    fit = fit_response(x, y, THREE, model_terms(3, "quadratic"))
    lof, pe, res = fit.anova_row("Lack of Fit"), fit.anova_row("Pure Error"), fit.anova_row("Residual")
    assert pe.df == 5 and lof.df == res.df - 5
    assert lof.sum_sq + pe.sum_sq == pytest.approx(res.sum_sq)
    assert lof.p < 0.01


def test_reduce_drops_insignificant_terms_and_keeps_the_model_hierarchical():
    x = _designs()["ccd"]
    beta = np.array([10, 3, 0, 0, 0, 0, 0, 4, 0, 0], float)  # only A and A^2 matter
    y = _y(x, beta) + np.random.default_rng(11).normal(0, 0.2, len(x))
    fit = backward_eliminate(x, y, THREE, model_terms(3, "quadratic"), alpha_out=0.1)
    assert {(1, 0, 0), (2, 0, 0)} <= set(fit.terms)
    assert len(fit.terms) < 9
    assert is_hierarchical(list(fit.terms))
    for row in fit.anova:  # what is left is significant, or needed by a higher term
        if row.term is not None and not required_by(row.term, list(fit.terms)):
            assert row.p <= 0.1


def test_box_cox_recommends_the_log_for_multiplicative_errors_and_nothing_for_additive():
    x = np.vstack([_designs()["ccd"]] * 3)
    rng = np.random.default_rng(2)
    eta = 1.0 + 0.8 * THREE[0].code(x[:, 0]) + 0.5 * THREE[1].code(x[:, 1])
    terms = model_terms(3, "linear")
    logged = fit_response(x, np.exp(eta + rng.normal(0, 0.4, len(x))), THREE, terms).box_cox
    assert logged.recommended and logged.ci_low <= 0 <= logged.ci_high
    additive = fit_response(x, 20 + eta + rng.normal(0, 0.2, len(x)), THREE, terms).box_cox
    assert not additive.recommended and additive.ci_low <= 1 <= additive.ci_high


def test_diagnostics_match_their_definitions():
    x = _designs()["bao2024"]
    y = _y(x) + np.random.default_rng(9).normal(0, 1, len(x))
    fit = fit_response(x, y, THREE, model_terms(3, "quadratic"))
    d = fit.diagnostics
    p = len(fit.coded)
    assert d.leverage.sum() == pytest.approx(p)
    r = d.residual / (fit.fit.std_dev * np.sqrt(1 - d.leverage))
    np.testing.assert_allclose(d.studentized, r, rtol=1e-10)
    np.testing.assert_allclose(d.cooks_distance, r**2 * d.leverage / (p * (1 - d.leverage)), rtol=1e-10)


def test_a_run_alone_at_its_point_has_leverage_one_and_no_leave_one_out_measures():
    # A CCD with one centre run: that run alone fixes the intercept's curvature, h = 1 to round-off.
    # Its studentised residual and Cook's distance are 0/0, which gave a Cook's distance of 1e12.
    two = THREE[:2]
    x = make_design("ccd", two, center=1).table[["a_mm", "b_s"]].to_numpy(float)
    coded = np.column_stack([f.code(x[:, j]) for j, f in enumerate(two)])
    y = model_matrix(coded, model_terms(2, "quadratic")) @ np.array([5.0, 1.0, -2.0, 0.5, 1.5, -0.7])
    y = y + np.random.default_rng(3).normal(0, 0.3, len(x))
    d = fit_response(x, y, two, model_terms(2, "quadratic")).diagnostics
    centre = int(np.argmax(d.leverage))
    assert d.leverage[centre] == pytest.approx(1.0, abs=1e-12)
    for measure in (d.studentized, d.externally_studentized, d.cooks_distance, d.dffits):
        assert np.isnan(measure[centre])
        assert np.isfinite(np.delete(measure, centre)).all()


def test_rsm_fit_warns_when_replicates_are_identical_and_only_then(tmp_path, capsys):
    import pandas as pd

    from rsm.cli import main

    x = make_design("box-behnken", THREE, center=3).table[["a_mm", "b_s", "c_N"]].to_numpy(float)
    coded = np.column_stack([f.code(x[:, j]) for j, f in enumerate(THREE)])
    y = _y(x) + 0.3 * coded[:, 0] ** 3           # a cubic the quadratic lacks, no noise: a deterministic solver
    runs = pd.DataFrame(x, columns=["a_mm", "b_s", "c_N"]).assign(y=y)
    argv = ["fit", None, "--factors", "a_mm,b_s,c_N", "--response", "y", "-q", "--json", None]
    runs.to_csv(tmp_path / "same.csv", index=False)
    argv[1], argv[-1] = str(tmp_path / "same.csv"), str(tmp_path / "same.json")
    assert main(argv) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rsm fit: warning: y: the replicated runs have identical responses "
                                               "(pure error 0 on 2 df")
    lof = next(r for r in __import__("json").loads((tmp_path / "same.json").read_text())["responses"]["y"]["anova"]
               if r["source"] == "Lack of Fit")
    assert lof["df"] == 3 and lof["p"] == 0.0           # the fit itself is unchanged: F infinite, p 0
    centre = np.flatnonzero(np.all(coded == 0, axis=1))
    runs.loc[centre, "y"] += [0.01, -0.02, 0.01]         # replicates that differ: no warning
    runs.to_csv(tmp_path / "spread.csv", index=False)
    argv[1], argv[-1] = str(tmp_path / "spread.csv"), str(tmp_path / "spread.json")
    assert main(argv) == 0
    assert capsys.readouterr().err == ""
