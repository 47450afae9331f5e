"""Goal, bound and point parsing, and how a problem is assembled from them."""
import numpy as np
import pytest

from rsm.errors import RsmInputError
from rsm.factors import Factor
from rsm.fit.model import FittedModel
from rsm.optimise import Bound, GoalSpec, build_optimisation_problem, parse_bound, parse_goal, parse_point, parse_weight

FACTORS = (Factor("angle_deg", 0, 90), Factor("pull_mm_s", 0, 10))


def models():
    terms = ((1, 0), (0, 1))
    return {"force_N": FittedModel("force_N", FACTORS, terms, np.array([10.0, -2.0, 1.0]), 0.01 * np.eye(3), 1.0, 5)}


def test_goal_forms_and_aliases():
    assert parse_goal("force_N=min:5:15") == ("force_N", "minimize", 5.0, 15.0, None)
    assert parse_goal("force_N=maximise:5:15")[1] == "maximize"
    assert parse_goal("time_s=target:0.7:1.0:1.3") == ("time_s", "target", 0.7, 1.3, 1.0)
    assert parse_goal("angle_deg=range:0:45")[1] == "in_range"
    assert parse_goal("force_N=min") == ("force_N", "minimize", None, None, None)
    assert parse_goal("time_s=target:1.0") == ("time_s", "target", None, None, 1.0)


@pytest.mark.parametrize("spec, message", [
    ("force_N:min:5:15", "must be NAME="),
    ("force_N=min:5", "must be NAME=min:LOW:HIGH"),
    ("time_s=target:0.7:1.3", "target:LOW:TARGET:HIGH"),
    ("time_s=target", "target:LOW:TARGET:HIGH"),
    ("force_N=min:five:15", "'five' is not a number"),
    ("force_N=min:nan:15", "not a finite number"),
])
def test_malformed_goals_are_one_line_errors(spec, message):
    with pytest.raises(RsmInputError, match=message):
        parse_goal(spec)


def test_weights_are_one_or_two_numbers():
    assert parse_weight("time_s=2") == ("time_s", 2.0, 2.0)
    assert parse_weight("time_s=1:3") == ("time_s", 1.0, 3.0)


def test_points_need_every_factor_once():
    names = ["angle_deg", "pull_mm_s"]
    assert parse_point("angle_deg=58.4, pull_mm_s=3", names) == {"angle_deg": 58.4, "pull_mm_s": 3.0}
    with pytest.raises(RsmInputError, match="given twice"):
        parse_point("angle_deg=1,angle_deg=2,pull_mm_s=3", names)


def test_bounds_default_to_the_fitted_range_and_imply_in_range_goals():
    p = build_optimisation_problem(models(), [GoalSpec("force_N", "minimize", 5, 15)])
    assert [(b.low, b.high) for b in p.bounds] == [(0, 90), (0, 10)]
    factor_goals = [g for g in p.goals if g.on_factor]
    assert [(g.name, g.kind, g.counted) for g in factor_goals] == [("angle_deg", "in_range", False),
                                                                   ("pull_mm_s", "in_range", False)]
    assert p.default_goals == ("angle_deg", "pull_mm_s")


def test_a_factor_goal_sets_the_bound_when_none_is_given():
    p = build_optimisation_problem(models(), [GoalSpec("force_N", "minimize", 5, 15), GoalSpec("angle_deg", "maximize", 10, 80)])
    assert (p.bounds[0].low, p.bounds[0].high) == (10, 80)
    assert p.default_goals == ("pull_mm_s",)


def test_factor_goal_limits_beyond_the_fitted_range_do_not_widen_the_search():
    p = build_optimisation_problem(models(), [GoalSpec("force_N", "minimize", 5, 15), GoalSpec("angle_deg", "minimize", 0, 200)])
    assert (p.bounds[0].low, p.bounds[0].high) == (0, 90)
    assert [g.upper for g in p.goals if g.name == "angle_deg"] == [200]
    with pytest.raises(RsmInputError, match="lie outside its fitted range"):
        build_optimisation_problem(models(), [GoalSpec("force_N", "minimize", 5, 15), GoalSpec("angle_deg", "maximize", 100, 200)])


def test_a_bound_typed_with_fewer_digits_than_the_range_is_not_extrapolation():
    f = (Factor("angle_deg", 0, 90), Factor("pull_mm_s", 0, 10.000000001))
    m = {"force_N": FittedModel("force_N", f, ((1, 0), (0, 1)), np.array([1.0, 1, 1]), np.eye(3), 1.0, 5)}
    build_optimisation_problem(m, [GoalSpec("force_N", "minimize", 0, 1)], bounds=[Bound("pull_mm_s", 0, 10.0)])
    with pytest.raises(RsmInputError, match="outside the fitted range"):
        build_optimisation_problem(m, [GoalSpec("force_N", "minimize", 0, 1)], bounds=[Bound("pull_mm_s", 0, 10.1)])


def test_two_bounds_for_one_factor_are_refused():
    with pytest.raises(RsmInputError, match="two bounds for angle_deg"):
        build_optimisation_problem(models(), [GoalSpec("force_N", "minimize", 5, 15)],
                      bounds=[parse_bound("angle_deg=0:10"), parse_bound("angle_deg=0:20")])


def observed_models(observed=(4.0, 16.0)):
    m = models()["force_N"]
    return {"force_N": FittedModel(m.response, m.factors, m.terms, m.coef_coded, m.cov_coded, m.sigma, m.df_resid,
                                   observed_range=observed)}


def test_a_goal_without_limits_takes_design_experts_defaults_the_observed_and_the_fitted_range():
    problem = build_optimisation_problem(observed_models(), [GoalSpec(*parse_goal("force_N=min")),
                                                             GoalSpec(*parse_goal("angle_deg=max"))])
    goals = {g.name: g for g in problem.goals}
    assert (goals["force_N"].lower, goals["force_N"].upper) == (4.0, 16.0)
    assert (goals["angle_deg"].lower, goals["angle_deg"].upper) == (0.0, 90.0)
    assert problem.observed_limits == ("force_N", "angle_deg")
    given = build_optimisation_problem(observed_models(), [GoalSpec(*parse_goal("force_N=min:4:16")),
                                                           GoalSpec(*parse_goal("angle_deg=max:0:90"))])
    assert [g.to_dict() for g in given.goals] == [g.to_dict() for g in problem.goals]
    assert [g.get("limits") for g in problem.to_dict()["goals"]] == ["observed range", "fitted range", None]


@pytest.mark.parametrize("spec, observed, message", [
    ("force_N=min", None, "needs its limits .* does not record force_N's observed range"),
    ("force_N=min", (5.0, 5.0), "every fitted run has force_N = 5"),
    ("force_N=target:20", (4.0, 16.0), "the target 20 lies outside force_N's observed range 4 to 16"),
])
def test_a_goal_without_limits_that_has_no_default_is_one_line(spec, observed, message):
    with pytest.raises(RsmInputError, match=message):
        build_optimisation_problem(observed_models(observed), [GoalSpec(*parse_goal(spec))])


def test_rsm_fit_records_the_observed_range_and_rsm_optimise_uses_it(rsm_cli, tmp_path):
    import json

    import pandas as pd

    x = np.array([[a, p] for a in (0, 45, 90) for p in (0, 5, 10)], dtype=float)
    y = 10 - 0.05 * x[:, 0] + 0.4 * x[:, 1] + 0.001 * x[:, 0] ** 2 + np.array([0.1, -0.2, 0.05, 0.0, 0.1,
                                                                               -0.1, 0.2, -0.05, 0.0])
    data = tmp_path / "d.csv"
    pd.DataFrame({"angle_deg": x[:, 0], "pull_mm_s": x[:, 1], "force_N": y}).to_csv(data, index=False)
    fit = tmp_path / "fit.json"
    assert rsm_cli("fit", data, "--factors", "angle_deg,pull_mm_s", "--response", "force_N", "--json", fit,
                   "--model", "2fi").returncode == 0
    assert json.loads(fit.read_text())["responses"]["force_N"]["model"]["observed_range"] == [y.min(), y.max()]
    out = {}
    for spec in ("force_N=min", f"force_N=min:{float(y.min())!r}:{float(y.max())!r}"):
        res = rsm_cli("optimise", fit, "--goal", spec, "--json", "-")
        assert res.returncode == 0, res.stderr
        out[spec] = json.loads(res.stdout)
    first, second = out.values()
    assert first["solutions"] == second["solutions"] and first["goals"][0]["limits"] == "observed range"
    old = json.loads(fit.read_text())
    del old["responses"]["force_N"]["model"]["observed_range"]   # a fit file of an older rsm fit
    fit.write_text(json.dumps(old))
    res = rsm_cli("optimise", fit, "--goal", "force_N=min")
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "refit to get it" in res.stderr
