"""Desirability functions against hand-computed values (Design-Expert's definitions), at and
beyond the limits, with weights other than 1, targets and importances."""
import numpy as np
import pytest

from rsm.factors import Factor
from rsm.fit.model import FittedModel
from rsm.optimise import GoalSpec, build_optimisation_problem
from rsm.optimise import desirability as dfun
from rsm.optimise.evaluate import Evaluator
from rsm.optimise.goals import Goal


def test_minimize_is_one_below_the_lower_limit_and_zero_above_the_upper():
    y = [-3.0, 4.0, 5.0, 10.0, 15.0, 16.0]
    assert dfun.minimize(y, 5.0, 15.0).tolist() == [1.0, 1.0, 1.0, 0.5, 0.0, 0.0]


def test_minimize_weight_bends_the_ramp():
    # (15 - 10) / (15 - 5) = 0.5; 0.5**2 = 0.25; 0.5**0.5 = 0.70710678...
    assert dfun.minimize(10.0, 5.0, 15.0, 2.0) == pytest.approx(0.25, abs=1e-15)
    assert dfun.minimize(10.0, 5.0, 15.0, 0.5) == pytest.approx(0.7071067811865476, abs=1e-15)
    # (15 - 7) / 10 = 0.8; 0.8**3 = 0.512
    assert dfun.minimize(7.0, 5.0, 15.0, 3.0) == pytest.approx(0.512, abs=1e-15)


def test_maximize_is_zero_below_the_lower_limit_and_one_above_the_upper():
    y = [-1.0, 0.0, 2.5, 10.0, 12.0]
    assert dfun.maximize(y, 0.0, 10.0).tolist() == [0.0, 0.0, 0.25, 1.0, 1.0]
    assert dfun.maximize(2.5, 0.0, 10.0, 2.0) == pytest.approx(0.0625, abs=1e-15)


def test_target_rises_to_one_at_the_target_and_falls_to_zero_at_the_limits():
    y = [-1.0, 0.0, 2.0, 4.0, 7.0, 10.0, 11.0]
    assert dfun.target(y, 0.0, 4.0, 10.0).tolist() == [0.0, 0.0, 0.5, 1.0, 0.5, 0.0, 0.0]


def test_target_has_one_weight_per_side():
    # below: (2 - 0) / (4 - 0) = 0.5, r1 = 2 -> 0.25;  above: (10 - 7) / (10 - 4) = 0.5, r2 = 0.5 -> 0.7071...
    d = dfun.target([2.0, 7.0], 0.0, 4.0, 10.0, weight_low=2.0, weight_high=0.5)
    assert d[0] == pytest.approx(0.25, abs=1e-15)
    assert d[1] == pytest.approx(0.7071067811865476, abs=1e-15)


def test_in_range_is_one_inside_including_the_limits_and_zero_outside():
    y = [0.99, 1.0, 2.0, 3.0, 3.01]
    assert dfun.in_range(y, 1.0, 3.0).tolist() == [0.0, 1.0, 1.0, 1.0, 0.0]


def test_overall_is_the_geometric_mean_with_equal_importances():
    # sqrt(0.5 * 0.8) = sqrt(0.4) = 0.6324555320336759
    D = dfun.overall([[0.5, 0.8]], [3, 3], [True, True])
    assert D[0] == pytest.approx(0.6324555320336759, abs=1e-15)


def test_overall_weights_each_d_by_its_importance():
    # (0.5**3 * 0.8**1) ** (1/4) = 0.1 ** 0.25 = 0.5623413251903491
    assert dfun.overall([[0.5, 0.8]], [3, 1], [True, True])[0] == pytest.approx(0.5623413251903491, abs=1e-15)
    # (0.5**5 * 0.8) ** (1/6) = 0.025 ** (1/6) = 0.5407419...
    assert dfun.overall([[0.5, 0.8]], [5, 1], [True, True])[0] == pytest.approx(0.025 ** (1 / 6), abs=1e-15)


def test_in_range_goals_gate_d_but_do_not_count_in_the_exponent():
    # Design-Expert: in_range d multiply D but are not counted in n
    inside = dfun.overall([[0.5, 0.8, 1.0]], [1, 1, 1], [True, True, False])
    outside = dfun.overall([[0.5, 0.8, 0.0]], [1, 1, 1], [True, True, False])
    assert inside[0] == pytest.approx(0.6324555320336759, abs=1e-15)
    assert outside[0] == 0.0


def test_one_zero_desirability_makes_the_overall_zero():
    assert dfun.overall([[0.0, 0.9]], [1, 5], [True, True])[0] == 0.0


def test_violation_is_zero_where_d_is_positive_and_grows_beyond_the_zero_limit():
    assert dfun.violation([10.0, 15.0, 20.0], "minimize", 5.0, 15.0).tolist() == [0.0, 0.0, 0.5]
    assert dfun.violation([-5.0, 0.0, 20.0], "maximize", 0.0, 10.0).tolist() == [0.5, 0.0, 0.0]
    assert dfun.violation([-5.0, 5.0, 20.0], "target", 0.0, 10.0).tolist() == [0.5, 0.0, 1.0]


def _problem_with(goals, weights=None, importances=None):
    f = [Factor("a_mm", 0.0, 1.0), Factor("b_mm", 0.0, 1.0)]
    terms = ((1, 0), (0, 1))
    models = {n: FittedModel(n, tuple(f), terms, np.array(c), 0.01 * np.eye(3), 0.1, 5)
              for n, c in (("y1", [1.0, 2.0, -1.0]), ("y2", [0.0, 0.5, 3.0]))}
    return build_optimisation_problem(models, goals, weights=weights, importances=importances)


def test_the_search_evaluator_agrees_with_the_reference_functions():
    """The vectorised evaluator rewrites every goal in one form; it must give the same d and D."""
    problem = _problem_with([GoalSpec("y1", "target", -1.0, 3.0, 0.5), GoalSpec("y2", "maximize", -2.0, 2.0),
                             GoalSpec("a_mm", "minimize", 0.0, 1.0)],
                            weights={"y1": (2.0, 0.4), "y2": (3.0, 3.0), "a_mm": (0.5, 0.5)},
                            importances={"y1": 5, "y2": 2, "a_mm": 1})
    ev = Evaluator(problem)
    z = np.random.default_rng(0).uniform(-1, 1, (500, 2))
    values = ev.values(z)
    D, d = ev.desirability(z)
    ref_d = np.column_stack([g.desirability(values[:, i]) for i, g in enumerate(problem.goals)])
    assert np.allclose(d, ref_d, atol=1e-14, rtol=0)
    ref_D = dfun.overall(ref_d, [g.importance for g in problem.goals], [g.counted for g in problem.goals])
    assert np.allclose(D, ref_D, atol=1e-14, rtol=0)
    assert 0.0 < D.max() and D.min() == 0.0  # the sample covers both sides of the limits


def test_the_analytic_gradient_matches_finite_differences():
    from scipy.optimize import approx_fprime
    problem = _problem_with([GoalSpec("y1", "target", -1.0, 3.0, 0.5), GoalSpec("y2", "maximize", -2.0, 2.0)],
                            weights={"y1": (2.0, 0.4)})
    ev = Evaluator(problem)
    for z in np.random.default_rng(1).uniform(-0.9, 0.9, (20, 2)):
        f, g = ev.objective_grad(z)
        assert f == pytest.approx(float(ev.objective(z[None, :])[0]), abs=1e-14)
        fd = approx_fprime(z, lambda q: float(ev.objective(q[None, :])[0]), 1e-7)
        assert np.allclose(g, fd, atol=1e-5)


def test_factor_goals_enter_d_like_response_goals():
    problem = _problem_with([GoalSpec("y1", "maximize", -2.0, 4.0), GoalSpec("a_mm", "maximize", 0.0, 1.0)])
    ev = Evaluator(problem)
    # a = 0.25 (z = -0.5), b = 0.5 (z = 0): y1 = 1 + 2(-0.5) - 0 = 0 -> d = 2/6; d(a) = 0.25
    D, d = ev.desirability(np.array([[-0.5, 0.0]]))
    names = [g.name for g in problem.goals]
    assert d[0, names.index("y1")] == pytest.approx(1 / 3)
    assert d[0, names.index("a_mm")] == pytest.approx(0.25)
    assert D[0] == pytest.approx(np.sqrt(0.25 / 3))


def test_goal_reports_its_design_expert_parameters():
    g = Goal("time_s", "target", 0.7, 1.3, 1.0, 2.0, 0.5, 4)
    assert g.to_dict() == {"name": "time_s", "on": "response", "goal": "target", "lower": 0.7, "upper": 1.3,
                           "target": 1.0, "weight_low": 2.0, "weight_high": 0.5, "importance": 4,
                           "counted_in_D": True}


def test_the_evaluator_predicts_like_the_models_for_cubic_and_reduced_term_sets():
    from rsm.terms import model_terms
    f = (Factor("a_mm", -2.0, 3.0), Factor("b_mm", 0.0, 1.0), Factor("c_mm", 5.0, 9.0))
    rng = np.random.default_rng(7)
    cubic = tuple(model_terms(3, "cubic"))
    reduced = cubic[:4] + cubic[9:11]
    models = {n: FittedModel(n, f, t, rng.normal(size=len(t) + 1), 0.01 * np.eye(len(t) + 1), 0.1, 5)
              for n, t in (("y1", cubic), ("y2", reduced))}
    problem = build_optimisation_problem(models, [GoalSpec("y1", "maximize", -1.0, 1.0)])
    ev = Evaluator(problem)
    z = rng.uniform(-1, 1, (50, 3))
    x = ev.decode(z)
    expected = np.column_stack([models["y1"].predict(x), models["y2"].predict(x)])
    assert np.allclose(ev.responses(z), expected, atol=1e-12)
    assert np.allclose(ev.responses(z[:3]), expected[:3], atol=1e-12)  # the few-point path
    v, _ = ev.values_jac(z[0])
    assert np.allclose(v[0], expected[0, 0], atol=1e-12)
