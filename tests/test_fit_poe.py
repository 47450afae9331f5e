"""Propagation of error (rsm optimise --factor-sd): the spread a response gets at a setting when the
factors err by normal errors of given sd, exact for models of order at most two."""
import json

import numpy as np
import pytest

from rsm.cli import main
from rsm.factors import Factor
from rsm.fit.model import FittedModel
from rsm.fit.poe import gradient_hessian, propagate
from rsm.terms import model_terms
from test_optimise_equal import _fit_file

FACTORS = (Factor("angle_deg", 0, 90), Factor("pull_mm_s", 1, 10), Factor("stalk_length_mm", 10, 30))


def model(order, seed=0, sigma=0.5):
    terms = model_terms(3, order)
    coef = np.random.default_rng(seed).normal(0, 2, len(terms) + 1)
    return FittedModel("force_N", FACTORS, tuple(terms), coef, np.eye(len(coef)) * 0.01, sigma, 10)


def test_a_linear_model_transmits_each_slope_times_its_sd():
    m = model("linear")
    slopes = m.coef_coded[1:] / np.array([f.half_range for f in FACTORS])   # per unit of each factor
    sd = {"angle_deg": 3.0, "pull_mm_s": 0.4, "stalk_length_mm": 1.5}
    p = propagate(m, [45, 5, 20], sd)
    want = np.sqrt(np.sum(slopes ** 2 * np.array(list(sd.values())) ** 2))
    assert p.from_factors_sd == pytest.approx(want, rel=1e-12)
    assert p.poe == pytest.approx(np.sqrt(want ** 2 + 0.5 ** 2), rel=1e-12)
    assert sum(p.first_order_share.values()) == pytest.approx(1.0)


def test_the_gradient_is_the_models_slope():
    m = model("cubic", seed=3)
    x = np.array([30.0, 7.0, 12.0])
    g, H = gradient_hessian(m, x)
    h = 1e-5 * np.array([f.half_range for f in FACTORS])
    fd = [(m.predict([x + h[i] * np.eye(3)[i]])[0] - m.predict([x - h[i] * np.eye(3)[i]])[0]) / (2 * h[i]) for i in range(3)]
    np.testing.assert_allclose(g, fd, rtol=1e-6)
    np.testing.assert_allclose(H, H.T, rtol=1e-12, atol=1e-15)


def test_for_a_quadratic_the_formula_is_the_spread_of_the_model_under_random_factor_errors():
    m = model("quadratic", seed=1)
    x = np.array([60.0, 3.0, 25.0])
    sd = np.array([6.0, 1.0, 3.0])
    p = propagate(m, x, dict(zip([f.name for f in FACTORS], sd)))
    y = m.predict(x + np.random.default_rng(7).normal(size=(400_000, 3)) * sd)
    assert p.from_factors_sd == pytest.approx(y.std(), rel=0.01)


def test_exact_factors_leave_only_the_residual_spread():
    p = propagate(model("quadratic"), [45, 5, 20], {})
    assert p.from_factors_sd == 0.0 and p.poe == 0.5


def test_rsm_optimise_reports_the_poe_of_each_solution_and_point(tmp_path, capsys):
    fit = _fit_file(tmp_path)
    out = tmp_path / "o.json"
    assert main(["optimise", str(fit), "--goal", "force_N=min", "--goal", "time_s=min", "--at",
                 "angle_deg=45,pull_mm_s=5,stalk_length_mm=20", "--factor-sd", "angle_deg=2", "--factor-sd",
                 "pull_mm_s=0.3", "--solutions", "2", "--json", str(out), "--no-plot"]) == 0
    printed = capsys.readouterr().out
    assert "Propagation of error, each factor off its setting by a normal error of sd angle_deg 2, pull_mm_s 0.3" in printed
    poe = json.loads(out.read_text())["propagation_of_error"]
    assert poe["factor_sd"] == {"angle_deg": 2.0, "pull_mm_s": 0.3}
    labels = {r["label"] for r in poe["rows"]}
    assert "at" in labels and "1" in labels
    assert all(r["poe"] >= r["residual_sd"] for r in poe["rows"])


@pytest.mark.parametrize("spec, message", [
    ("stalk=1", "--factor-sd stalk: not a factor of the fit (angle_deg, pull_mm_s, stalk_length_mm)"),
    ("angle_deg=-1", "--factor-sd angle_deg=-1: an sd is a number >= 0"),
    ("angle_deg", "--factor-sd 'angle_deg' must be FACTOR=SD, e.g. angle_deg=2"),
    ("angle_deg=1e300", "--factor-sd angle_deg=1e300 reaches beyond +-1e+15; no factor's range can reach there"),
])
def test_a_bad_factor_sd_is_one_line_exit_2(tmp_path, capsys, spec, message):
    fit = _fit_file(tmp_path)
    capsys.readouterr()
    assert main(["optimise", str(fit), "--goal", "force_N=min", "--factor-sd", spec, "-q"]) == 2
    assert capsys.readouterr().err.splitlines() == [f"rsm optimise: error: {message}"]


# ---- a goal on the propagation of error: the robust setting ----------------------------------
def test_a_poe_goal_scores_the_poe_the_table_reports(tmp_path):
    fit = _fit_file(tmp_path)
    out = tmp_path / "o.json"
    assert main(["optimise", str(fit), "--goal", "force_N=min", "--goal", "force_N.poe=min:0.01:1", "--factor-sd",
                 "angle_deg=3", "--solutions", "1", "--json", str(out), "-q", "--no-plot"]) == 0
    data = json.loads(out.read_text())
    best = data["solutions"][0]
    poe = next(r["poe"] for r in data["propagation_of_error"]["rows"] if r["label"] == "1" and r["response"] == "force_N")
    assert 0.01 < poe < 1
    assert best["desirability"]["individual"]["force_N.poe"] == pytest.approx((1 - poe) / (1 - 0.01), rel=1e-9)


def test_minimising_the_poe_alone_finds_where_the_response_is_flat_in_the_erring_factor(tmp_path):
    from rsm.fit.model import load_models
    fit = _fit_file(tmp_path)
    out = tmp_path / "o.json"
    # an in_range goal keeps force_N out of D; the POE of an angle error alone is smallest where the
    # force's slope in angle is zero (its curvature in angle is constant: a quadratic)
    assert main(["optimise", str(fit), "--goal", "force_N=in_range:-100:100", "--goal", "force_N.poe=min:0:5",
                 "--factor-sd", "angle_deg=2", "--solutions", "1", "--json", str(out), "-q", "--no-plot"]) == 0
    best = json.loads(out.read_text())["solutions"][0]["factors"]
    model = load_models(fit)["force_N"]
    point = [best[f.name] for f in model.factors]
    slope = gradient_hessian(model, point)[0][0]
    assert abs(slope) * 2 < 1e-3 * model.sigma
    assert propagate(model, point, {"angle_deg": 2}).curvature_share > 0.99   # there only the curvature transmits


def test_the_search_gets_the_poe_goals_slope(tmp_path):
    from rsm.fit.model import load_models
    from rsm.optimise import GoalSpec, build_optimisation_problem
    from rsm.optimise.evaluate import Evaluator
    models = load_models(_fit_file(tmp_path))
    problem = build_optimisation_problem(models, [GoalSpec("force_N", "minimize", 0, 20),
                                                  GoalSpec("force_N.poe", "minimize", 0, 3)],
                                         factor_sd={"angle_deg": 2.0, "pull_mm_s": 0.4})
    ev = Evaluator(problem)
    z = np.array([0.3, -0.2, 0.5])
    values, jac = ev.values_jac(z)
    np.testing.assert_allclose(values, ev.values(z[None, :])[0], rtol=1e-12)
    h = 1e-5
    fd = np.column_stack([(ev.values((z + h * e)[None, :])[0] - ev.values((z - h * e)[None, :])[0]) / (2 * h)
                          for e in np.eye(3)])
    np.testing.assert_allclose(jac, fd, rtol=1e-5, atol=1e-8)


@pytest.mark.parametrize("extra, message", [
    (["--goal", "force_N.poe=min:0:2"], "goal force_N.poe is on the propagation of error: give the factors' errors "
                                        "with --factor-sd FACTOR=SD"),
    (["--goal", "force_N.poe=min", "--factor-sd", "angle_deg=2"],
     "goal force_N.poe needs its limits, e.g. force_N.poe=min:LOW:HIGH in the response's units (a POE has no "
     "observed range to default to)"),
    (["--goal", "stalk_N.poe=min:0:2", "--factor-sd", "angle_deg=2"],
     "goal stalk_N.poe: stalk_N is not a response of the fit (force_N, time_s)"),
])
def test_a_poe_goal_asked_wrongly_is_one_line_exit_2(tmp_path, capsys, extra, message):
    fit = _fit_file(tmp_path)
    capsys.readouterr()
    assert main(["optimise", str(fit), "--goal", "force_N=min", *extra, "-q"]) == 2
    assert capsys.readouterr().err.splitlines() == [f"rsm optimise: error: {message}"]
