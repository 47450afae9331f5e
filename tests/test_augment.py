"""rsm augment (issue 18): the next runs that tell apart the candidates of an ambiguous diagnosis.

On pydoe's 3-factor CCD, x1^2 x2, x2 x3^2 and x2^3 coincide after the quadratic base, so rsm diagnose
reports them as one ambiguous group; four T-optimal runs separate them. The full count (200 data sets,
against random four-run augmentation) is benchmarks/bench_augment.py."""
import json

import numpy as np
import pandas as pd
import pytest
from pydoe import ccdesign

from rsm.designs.discriminate import discriminating_runs, non_centralities
from rsm.designs.optimal import candidate_grid
from rsm.diagnose.simulate import Scenario, draw_truth, make_dataset
from rsm.diagnose.simulate_augment import augment_trial
from rsm.factors import Factor, read_sidecar, write_sidecar
from rsm.terms import model_matrix, model_terms

FACTORS = (Factor("x1", -1, 1), Factor("x2", -1, 1), Factor("x3", -1, 1))
A2B, BC2, B3 = (2, 1, 0), (0, 1, 2), (0, 3, 0)
SC = Scenario(ccdesign(3), FACTORS, "a2b", 2.0)


@pytest.fixture(scope="module")
def diagnosed(tmp_path_factory):
    from conftest import run_cli
    d = tmp_path_factory.mktemp("aug")
    rng = np.random.default_rng(5)
    df = make_dataset(SC, draw_truth(SC, rng), rng)
    df.to_csv(d / "data.csv", index=False)
    write_sidecar(d / "data.csv", list(FACTORS))
    res = run_cli("diagnose", d / "data.csv", "--factors", "x1,x2,x3", "--response", "y", "--order-column", "run",
                  "--json", d / "diag.json", cwd=d)
    assert res.returncode == 0, res.stderr
    return d


def test_the_diagnosis_records_what_augment_needs_and_keeps_its_fields(diagnosed):
    doc = json.loads((diagnosed / "diag.json").read_text())
    assert {"response", "ambiguous", "effects", "candidates", "error_before"} <= set(doc)
    assert doc["inputs"]["data_path"] == str(diagnosed / "data.csv")
    assert doc["inputs"]["base"] == "quadratic" and [f["name"] for f in doc["inputs"]["factors"]] == ["x1", "x2", "x3"]
    assert {e["label"] for e in doc["ambiguous"][0]} == {"x1^2:x2", "x2:x3^2", "x2^3"}


def test_augment_writes_k_runs_inside_the_box_that_break_the_alias(diagnosed, rsm_cli):
    out = diagnosed / "next.csv"
    res = rsm_cli("augment", diagnosed / "diag.json", "--runs", "4", "-o", out, "--json", "-", "--force")
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    new = pd.read_csv(out)
    assert len(new) == 4 and list(new.columns) == ["run", "x1", "x2", "x3"]
    assert np.all(np.abs(new[["x1", "x2", "x3"]].to_numpy()) <= 1 + 1e-12)
    assert list(new["run"]) == [23, 24, 25, 26] and read_sidecar(out) == list(FACTORS)
    assert summary["min_noncentrality_before"] < 1e-8 < 10 < summary["min_noncentrality_after"]
    assert summary["max_correlation_before"] > 0.999 and summary["max_correlation_after"] < 0.95
    assert len(summary["pairs"]) == 6 and all(p["power_after"] > 0.5 for p in summary["pairs"])


def test_the_criterion_is_the_non_centrality_of_the_f_test_between_two_candidates():
    """lambda_ij = (extra SS of z_i over (X0, z_j) on noise-free data from candidate i) / sigma^2."""
    rng = np.random.default_rng(0)
    x = np.vstack([ccdesign(3), rng.uniform(-1, 1, (4, 3))])
    X0 = model_matrix(x, model_terms(3, "quadratic"))
    Z = model_matrix(x, [A2B, BC2, B3], with_intercept=False)
    sizes, sigma = np.array([1.5, -2.0, 0.7]), np.array([0.8, 1.1, 0.9])
    lam = non_centralities(X0, Z, sizes, sigma)
    beta0 = rng.standard_normal(X0.shape[1])
    for i in range(3):
        mean = X0 @ beta0 + sizes[i] * Z[:, i]
        for j in range(3):
            if i == j:
                continue
            rss = lambda X: float(np.sum((mean - X @ np.linalg.lstsq(X, mean, rcond=None)[0]) ** 2))  # noqa: E731
            extra = rss(np.column_stack([X0, Z[:, j]])) - rss(np.column_stack([X0, Z[:, j], Z[:, i]]))
            assert lam[i, j] == pytest.approx(extra / sigma[i] ** 2, rel=1e-9)


def test_t_optimal_runs_beat_every_one_of_200_random_grid_choices():
    rng = np.random.default_rng(1)
    df = make_dataset(SC, draw_truth(SC, rng), rng)
    x = df[["x1", "x2", "x3"]].to_numpy()
    grid = candidate_grid(3, 5)
    base = model_terms(3, "quadratic")
    res = discriminating_runs(x, df["y"].to_numpy(), base, [A2B, BC2, B3], 4, grid, starts=3, seed=0)
    X0o, Zo = model_matrix(x, base), model_matrix(x, [A2B, BC2, B3], with_intercept=False)
    for _ in range(200):
        pick = grid[rng.integers(0, len(grid), 4)]
        lam = non_centralities(np.vstack([X0o, model_matrix(pick, base)]),
                               np.vstack([Zo, model_matrix(pick, [A2B, BC2, B3], with_intercept=False)]),
                               res.sizes, res.sigma)
        assert np.nanmin(lam) <= res.criterion_after


@pytest.mark.slow
def test_after_augment_diagnose_names_the_planted_a2b_first_in_90_percent_and_beats_random_runs():
    n = 40  # the full count (200) is in benchmarks/bench_augment.py
    t = [augment_trial(SC, s, "t_optimal") for s in range(n)]
    r = [augment_trial(SC, s, "random") for s in range(n)]
    t_rate, r_rate = np.mean([o.hit for o in t]), np.mean([o.hit for o in r])
    assert t_rate >= 0.90, f"T-optimal augmentation: {t_rate:.3f}"
    assert t_rate > r_rate + 0.3, f"T-optimal {t_rate:.3f} against random {r_rate:.3f}"


# --- the base model the group is ambiguous in ------------------------------------------------------------

@pytest.fixture(scope="module")
def diagnosed_blocked(tmp_path_factory):
    """A CCD made on two days (cube and centres on mon, star and centres on tue), a 3-sd shift on tue
    and a planted x1^2 x2: rsm diagnose adds the day first, then stops on the x1^2 x2 alias group."""
    from conftest import run_cli
    d = tmp_path_factory.mktemp("augblk")
    x = ccdesign(3)
    n = len(x)
    day = np.where(np.arange(n) < n // 2, "mon", "tue")
    x1, x2, x3 = x.T
    y = (10 + 2 * x1 - x2 + 1.5 * x3 + 0.8 * x1 * x2 - x1**2 + 2.0 * x1**2 * x2 + np.where(day == "tue", 3.0, 0.0)
         + np.random.default_rng(1).normal(0, 1, n))
    pd.DataFrame({"run": np.arange(1, n + 1), "x1": x1, "x2": x2, "x3": x3, "day": day, "y": y}).to_csv(
        d / "data.csv", index=False)
    write_sidecar(d / "data.csv", list(FACTORS))
    res = run_cli("diagnose", d / "data.csv", "--factors", "x1,x2,x3", "--response", "y", "--json", d / "diag.json",
                  cwd=d)
    assert res.returncode == 0, res.stderr
    doc = json.loads((d / "diag.json").read_text())
    assert [e["label"] for e in doc["effects"]] == ["day"] and len(doc["ambiguous"]) == 1
    return d


def test_a_block_the_diagnosis_added_stays_in_the_model_the_group_is_ambiguous_in(diagnosed_blocked, rsm_cli):
    d = diagnosed_blocked
    res = rsm_cli("augment", d / "diag.json", "--runs", "4", "-o", d / "next.csv", "--json", "-", "--force")
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    assert summary["base_added"] == ["day"] and summary["base_extra_columns"] == ["day[tue]", "day[augment]"]
    # the noise is that of quadratic + day + candidate, refitted here by plain least squares
    df = pd.read_csv(d / "data.csv")
    x = df[["x1", "x2", "x3"]].to_numpy()
    for cand in summary["candidates"]:
        term = {"x1^2:x2": A2B, "x2:x3^2": BC2, "x2^3": B3}[cand["label"]]
        for with_day, expected in ((True, cand["sigma"]), (False, None)):
            X = model_matrix(x, model_terms(3, "quadratic") + [term])
            if with_day:
                X = np.column_stack([X, (df["day"] == "tue").to_numpy(float)])
            resid = df["y"].to_numpy() - X @ np.linalg.lstsq(X, df["y"].to_numpy(), rcond=None)[0]
            s = float(np.sqrt(resid @ resid / (len(df) - X.shape[1])))
            if expected is not None:
                assert s == pytest.approx(expected, rel=1e-9)
            else:
                assert s > 2 * cand["sigma"]   # what the day's shift did to the noise when it was left out


def test_the_new_runs_form_a_block_of_their_own_written_in_the_blocks_column(diagnosed_blocked, rsm_cli):
    d = diagnosed_blocked
    res = rsm_cli("augment", d / "diag.json", "--runs", "4", "-o", d / "wed.csv", "--new-block", "wed", "--force")
    assert res.returncode == 0, res.stderr
    new = pd.read_csv(d / "wed.csv")
    assert list(new.columns) == ["run", "x1", "x2", "x3", "day"] and set(new["day"]) == {"wed"}
    _one_line_exit_2(rsm_cli("augment", d / "diag.json", "--runs", "4", "-o", d / "x.csv", "--new-block", "tue"),
                     "already has a block tue")


def test_new_block_on_an_unblocked_diagnosis_gives_the_new_runs_an_intercept_of_their_own(diagnosed, rsm_cli):
    out = diagnosed / "day2.csv"
    res = rsm_cli("augment", diagnosed / "diag.json", "--runs", "4", "-o", out, "--new-block", "2", "--json", "-",
                  "--force")
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    assert summary["base_added"] == [] and summary["base_extra_columns"] == ["block[2]"]
    assert list(pd.read_csv(out)["block"]) == [2, 2, 2, 2]


def test_one_run_in_a_block_of_its_own_tells_nothing_apart():
    """Its own intercept fits it exactly: the non-centralities stay those of the existing runs."""
    rng = np.random.default_rng(2)
    df = make_dataset(SC, draw_truth(SC, rng), rng)
    x, y = df[["x1", "x2", "x3"]].to_numpy(), df["y"].to_numpy()
    base, grid = model_terms(3, "quadratic"), candidate_grid(3, 5)
    alone = discriminating_runs(x, y, base, [A2B, BC2, B3], 1, grid, starts=2, seed=0,
                                extra_old=np.zeros((len(x), 1)), extra_new=np.ones((1, 1)))
    assert alone.criterion_after == pytest.approx(alone.criterion_before, abs=1e-9)
    pooled = discriminating_runs(x, y, base, [A2B, BC2, B3], 1, grid, starts=2, seed=0)
    assert pooled.criterion_after > 1.0 > alone.criterion_after
    two = discriminating_runs(x, y, base, [A2B, BC2, B3], 2, grid, starts=2, seed=0,
                              extra_old=np.zeros((len(x), 1)), extra_new=np.ones((2, 1)))
    assert two.criterion_after > 1.0   # two runs in the new block compare with each other


def test_a_run_order_drift_the_diagnosis_added_is_continued_over_the_new_runs(diagnosed):
    from rsm.diagnose.next_runs import ambiguity_problem
    doc = json.loads((diagnosed / "diag.json").read_text())
    doc["effects"] = [{"kind": "run_order", "label": "run (quadratic drift)", "column": "run"}]
    data = pd.read_csv(diagnosed / "data.csv")
    prob = ambiguity_problem(doc, data, "data.csv")
    t = data["run"].to_numpy(float)
    mid = 0.5 * (t.min() + t.max())
    np.testing.assert_array_equal(prob.extra_old[:, 0], (t - mid) ** 2)
    np.testing.assert_array_equal(prob.extra_new(3)[:, 0], (t.max() + np.arange(1, 4) - mid) ** 2)


def test_outlying_runs_the_diagnosis_left_out_stay_out(diagnosed):
    from rsm.diagnose.next_runs import ambiguity_problem
    doc = json.loads((diagnosed / "diag.json").read_text())
    data = pd.read_csv(diagnosed / "data.csv")
    n = len(data)
    doc.update(n_runs=n, n_runs_used=n - 1, outliers=[{"run": 5, "studentized_residual": 5.0, "p_adjusted": 0.01}])
    prob = ambiguity_problem(doc, data, "data.csv")
    assert prob.left_out_runs == (5,) and len(prob.y) == n - 1
    np.testing.assert_array_equal(prob.y, np.delete(data["y"].to_numpy(), 4))


# --- bad input ----------------------------------------------------------------------------------------

def _one_line_exit_2(res, text):
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and text in res.stderr, res.stderr


def test_fewer_than_one_run_is_refused(diagnosed, rsm_cli):
    _one_line_exit_2(rsm_cli("augment", diagnosed / "diag.json", "--runs", "0", "-o", diagnosed / "x.csv"),
                     "--runs must be at least 1")


def _edited_diagnosis_is_refused(diagnosed, rsm_cli, tmp_path, edit, text):
    """``edit`` the diagnosis JSON in place; augmenting from it is one line, exit 2, and writes nothing."""
    doc = json.loads((diagnosed / "diag.json").read_text())
    edit(doc)
    (tmp_path / "d.json").write_text(json.dumps(doc))
    _one_line_exit_2(rsm_cli("augment", tmp_path / "d.json", "--runs", "4", "-o", tmp_path / "x.csv"), text)
    assert not (tmp_path / "x.csv").exists()


def test_a_diagnosis_without_an_ambiguous_group_is_refused(diagnosed, rsm_cli, tmp_path):
    _edited_diagnosis_is_refused(diagnosed, rsm_cli, tmp_path, lambda d: d.update(ambiguous=[]), "no ambiguous group")


def test_a_diagnosis_from_before_inputs_were_recorded_is_refused(diagnosed, rsm_cli, tmp_path):
    _edited_diagnosis_is_refused(diagnosed, rsm_cli, tmp_path, lambda d: d.pop("inputs"), "does not record its data")


def test_an_infeasible_region_is_refused(diagnosed, rsm_cli, tmp_path):
    _one_line_exit_2(rsm_cli("augment", diagnosed / "diag.json", "--runs", "4", "-o", tmp_path / "x.csv",
                             "--constraint", "x1 + x2 >= 5"), "candidate region is empty")


def test_an_existing_output_is_not_overwritten(diagnosed, rsm_cli):
    out = diagnosed / "keep.csv"
    out.write_text("precious\n")
    _one_line_exit_2(rsm_cli("augment", diagnosed / "diag.json", "--runs", "2", "-o", out), "--force")
    assert out.read_text() == "precious\n"


def test_a_covariate_the_diagnosis_added_is_refused_as_unknown_at_new_runs(diagnosed, rsm_cli, tmp_path):
    covariate = {"kind": "covariate", "label": "temperature", "column": "temperature"}
    _edited_diagnosis_is_refused(diagnosed, rsm_cli, tmp_path, lambda d: d.update(effects=[covariate]),
                                 "added covariate temperature")


def test_a_diagnosis_with_malformed_run_counts_is_refused_in_one_line(diagnosed, rsm_cli, tmp_path):
    _edited_diagnosis_is_refused(diagnosed, rsm_cli, tmp_path, lambda d: d.update(n_runs_used="many"), "malformed")


@pytest.mark.parametrize("levels, text", [("0", "--candidate-levels must be at least 2"),
                                          ("100000", "at most 100,000 are searched")])
def test_zero_or_too_many_candidate_levels_are_refused(diagnosed, rsm_cli, tmp_path, levels, text):
    _one_line_exit_2(rsm_cli("augment", diagnosed / "diag.json", "--runs", "2", "-o", tmp_path / "x.csv",
                             "--candidate-levels", levels), text)
    assert not (tmp_path / "x.csv").exists()


@pytest.mark.parametrize("extra, text", [(["--runs", "1001"], "--runs 1001 is more than 1,000"),
                                         (["--runs", "2", "--starts", "100000000"], "--starts 100000000 is more than")])
def test_unbounded_runs_or_starts_are_refused(diagnosed, rsm_cli, tmp_path, extra, text):
    _one_line_exit_2(rsm_cli("augment", diagnosed / "diag.json", "-o", tmp_path / "x.csv", *extra), text)
    assert not (tmp_path / "x.csv").exists()


def _first_candidate_term(term):
    return lambda d: d["ambiguous"][0][0].update(term=term)


@pytest.mark.parametrize("edit, text", [
    (lambda d: d.update(ambiguous="x"), "ambiguous must be a list of groups of candidates, not text"),
    (lambda d: d.update(ambiguous=[[]]), "ambiguous[0] is an empty group"),
    (lambda d: d.update(ambiguous=[["x1"]]), "ambiguous[0][0] must be an object"),
    (_first_candidate_term("x1"), "ambiguous[0][0].term must be an object, not text"),
    (_first_candidate_term({"Z": 1}), "ambiguous[0][0].term names 'Z', which is not a factor (x1, x2, x3)"),
    (_first_candidate_term({"x1": 99}), "ambiguous[0][0].term.x1 must be a whole power 1-6, not 99"),
    (_first_candidate_term({"x1": 1.5}), "ambiguous[0][0].term.x1 must be a whole power 1-6, not 1.5"),
    (lambda d: d["inputs"].update(factors=d["inputs"]["factors"][:2]), "names 'x3', which is not a factor (x1, x2)"),
    (lambda d: d["inputs"].update(factors="x1,x2,x3"), "inputs.factors must be a list, not text"),
    (lambda d: d.update(effects=[{"kind": "term", "label": "x9", "term": {"x9": 1}}]), "effects[0].term names 'x9'"),
])
def test_a_hand_edited_diagnosis_is_refused_naming_the_json_path_of_the_bad_part(diagnosed, rsm_cli, tmp_path,
                                                                                 edit, text):
    _edited_diagnosis_is_refused(diagnosed, rsm_cli, tmp_path, edit, text)


def test_a_group_with_a_repeated_candidate_is_refused_as_inseparable_by_any_run(diagnosed, rsm_cli, tmp_path):
    import copy
    _edited_diagnosis_is_refused(diagnosed, rsm_cli, tmp_path,
                                 lambda d: d["ambiguous"][0].append(copy.deepcopy(d["ambiguous"][0][0])),
                                 "ambiguous[0][3] is the same term as ambiguous[0][0]")
    rng = np.random.default_rng(3)
    df = make_dataset(SC, draw_truth(SC, rng), rng)
    with pytest.raises(ValueError, match="identical candidates cannot be told apart"):
        discriminating_runs(df[["x1", "x2", "x3"]].to_numpy(), df["y"].to_numpy(), model_terms(3, "quadratic"),
                            [A2B, BC2, A2B], 2, candidate_grid(3, 3), starts=1)


def test_the_power_at_non_centrality_zero_is_alpha_never_negative():
    from rsm.designs.discriminate import f_test_power
    assert f_test_power(0.0, 1, 10, 0.05) == 0.05      # scipy's ncf.sf gives -0.95 here
    assert f_test_power(1e-14, 1, 10, 0.05) == pytest.approx(0.05)
    assert 0.05 < f_test_power(3.0, 1, 10, 0.05) < f_test_power(30.0, 1, 10, 0.05) <= 1.0


def test_runs_that_separate_nothing_are_written_with_a_warning_that_the_power_is_alpha(diagnosed, rsm_cli, tmp_path):
    """On a 2-level grid every run is a corner, where x1^2 x2 = x2 x3^2 = x2^3 = x2: no pair is separated."""
    out = tmp_path / "corners.csv"
    res = rsm_cli("augment", diagnosed / "diag.json", "--runs", "4", "-o", out, "--candidate-levels", "2",
                  "--json", "-")
    assert res.returncode == 0 and out.exists(), res.stderr
    assert all(p["power_after"] == pytest.approx(0.05) for p in json.loads(res.stdout)["pairs"])
    assert res.stderr.count("\n") == 1 and "warning: the best runs found cannot separate 6 of 6" in res.stderr
    assert "no more than the 0.05 level" in res.stderr and "exit 0" in res.stderr
    good = rsm_cli("augment", diagnosed / "diag.json", "--runs", "4", "-o", tmp_path / "good.csv")
    assert good.returncode == 0 and "warning" not in good.stderr, good.stderr
