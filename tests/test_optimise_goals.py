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


@pytest.mark.parametrize("spec, message", [
    ("force_N:min:5:15", "must be NAME="),
    ("force_N=min:5", "must be NAME=min:LOW:HIGH"),
    ("time_s=target:0.7:1.3", "target:LOW:TARGET:HIGH"),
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
