"""Equal goals (Design-Expert's "is equal to", factors only): the factor is held at its value while
the search moves the others, e.g. the optimal motion for one apple's stalk length."""
import json

import numpy as np
import pytest

from rsm.cli import main
from rsm.errors import RsmInputError
from rsm.factors import Factor
from rsm.fit.model import FittedModel
from rsm.optimise import GoalSpec, SearchSettings, build_optimisation_problem, evaluate_at, optimise, parse_goal
from rsm.optimise.evaluate import Evaluator
from rsm.optimise.sweep import parse_sweep, run_sweep
from rsm.terms import model_terms
from test_optimise_search import independent_D

FACTORS = (Factor("angle_deg", 0, 90), Factor("pull_mm_s", 1, 10), Factor("stalk_length_mm", 10, 30))


def quadratic(rng, response, factors=FACTORS):
    terms = model_terms(len(factors), "quadratic")
    coef = rng.normal(0.0, 1.0, len(terms) + 1)
    return FittedModel(response, tuple(factors), tuple(terms), coef, 0.01 * np.eye(len(coef)), 0.5, 10,
                       observed_range=(-3.0, 3.0))


def problem_for(seed, held_value, extra_goals=()):
    rng = np.random.default_rng(seed)
    models = {"force_N": quadratic(rng, "force_N"), "time_s": quadratic(rng, "time_s")}
    goals = [GoalSpec("force_N", "minimize", -2.0, 2.0), GoalSpec("time_s", "maximize", -2.0, 2.0),
             GoalSpec("stalk_length_mm", "equal", None, None, held_value), *extra_goals]
    return build_optimisation_problem(models, goals)


def grid_best_with_held(problem, held_value, n=301):
    ev = Evaluator(problem)
    z_held = FACTORS[2].code(held_value)
    g = np.linspace(-1, 1, n)
    za, zp = np.meshgrid(g, g)
    z = np.column_stack([za.ravel(), zp.ravel(), np.full(za.size, z_held)])
    return float(ev.overall(z).max())


def test_the_equal_goal_parses_as_one_value():
    assert parse_goal("stalk_length_mm=equal:19.3") == ("stalk_length_mm", "equal", None, None, 19.3)
    assert parse_goal("stalk_length_mm=equal_to:20")[1] == "equal"
    for spec in ("stalk_length_mm=equal", "stalk_length_mm=equal:1:2"):
        with pytest.raises(RsmInputError, match="must be NAME=equal:VALUE"):
            parse_goal(spec)


@pytest.mark.parametrize("seed", range(12))
def test_a_held_factor_stays_at_its_value_and_the_others_are_never_beaten_by_a_grid(seed):
    held = float(np.random.default_rng(100 + seed).uniform(10, 30))
    problem = problem_for(seed, held)
    result = optimise(problem, SearchSettings(seed=seed))
    best = result.best
    assert best.factors["stalk_length_mm"] == pytest.approx(held, rel=1e-12)
    assert best.overall == pytest.approx(independent_D(problem, best.factors), abs=1e-12)
    assert best.overall >= grid_best_with_held(problem, held) - 1e-6
    assert all(s.factors["stalk_length_mm"] == pytest.approx(held, rel=1e-12) for s in result.solutions)


def test_holding_a_factor_where_the_free_optimum_has_it_gives_the_free_optimums_desirability():
    rng = np.random.default_rng(7)
    models = {"force_N": quadratic(rng, "force_N"), "time_s": quadratic(rng, "time_s")}
    goals = [GoalSpec("force_N", "minimize", -2.0, 2.0), GoalSpec("time_s", "maximize", -2.0, 2.0)]
    free = optimise(build_optimisation_problem(models, goals)).best
    held = optimise(build_optimisation_problem(
        models, goals + [GoalSpec("stalk_length_mm", "equal", None, None, free.factors["stalk_length_mm"])])).best
    assert held.overall == pytest.approx(free.overall, abs=1e-9)
    assert held.overall <= free.overall + 1e-12      # holding can only cost desirability


def test_an_equal_goal_does_not_count_in_D_and_an_at_point_elsewhere_gets_d_zero():
    problem = problem_for(3, 20.0)
    goal = next(g for g in problem.goals if g.name == "stalk_length_mm")
    assert goal.kind == "equal" and not goal.counted and goal.to_dict()["value"] == 20.0
    best = optimise(problem).best
    elsewhere = evaluate_at(problem, {**best.factors, "stalk_length_mm": 25.0})
    assert elsewhere.desirability["stalk_length_mm"] == 0.0 and elsewhere.overall == 0.0


def test_a_swept_value_re_optimises_the_free_factors_at_each_held_value():
    problem = problem_for(4, 20.0)
    sweep = run_sweep(problem, parse_sweep("stalk_length_mm.value=12:28:5"))
    for point, value in zip(sweep.points, (12.0, 16.0, 20.0, 24.0, 28.0)):
        assert point.best.factors["stalk_length_mm"] == pytest.approx(value, rel=1e-12)
        assert point.best.overall >= grid_best_with_held(problem_for(4, value), value, n=151) - 1e-6


@pytest.mark.parametrize("change, message", [
    (dict(goals=[GoalSpec("time_s", "equal", None, None, 1.0)]), "an equal goal holds a factor"),
    (dict(goals=[GoalSpec("stalk_length_mm", "equal", None, None, 40.0)]), "lies outside the fitted range 10:30"),
    (dict(bounds=True), "its equal goal holds it at 20; give one or the other"),
    (dict(importances={"stalk_length_mm": 5}), "an equal goal holds the factor and takes no importance"),
    (dict(constraints=["stalk_length_mm + angle_deg <= 5"]), "with stalk_length_mm = 20 held satisfies"),
])
def test_contradictory_equal_goals_are_one_line_errors(change, message):
    from rsm.optimise.goals import Bound

    rng = np.random.default_rng(0)
    models = {"force_N": quadratic(rng, "force_N"), "time_s": quadratic(rng, "time_s")}
    goals = [GoalSpec("force_N", "minimize", -2.0, 2.0)]
    held = change.get("goals", [GoalSpec("stalk_length_mm", "equal", None, None, 20.0)])
    kwargs = {k: v for k, v in change.items() if k in ("importances", "constraints")}
    if change.get("bounds"):
        kwargs["bounds"] = [Bound("stalk_length_mm", 15.0, 25.0)]
    with pytest.raises(RsmInputError, match=message):
        build_optimisation_problem(models, goals + held, **kwargs)


def test_only_an_equal_goal_has_a_value_to_sweep_and_it_has_nothing_else():
    from rsm.optimise.sweep import swept_problem

    problem = problem_for(5, 20.0)
    with pytest.raises(RsmInputError, match="only an equal goal has a value"):
        swept_problem(problem, parse_sweep("force_N.value=0:1:2"), 0.0)
    with pytest.raises(RsmInputError, match="held by an equal goal; sweep its value"):
        swept_problem(problem, parse_sweep("stalk_length_mm.lower=12:14:2"), 12.0)


def _fit_file(tmp_path):
    """rsm fit on a seeded quadratic over angle, pull speed and stalk length (a 3^3 grid)."""
    rng = np.random.default_rng(11)
    grid = np.array(np.meshgrid([0, 45, 90], [1, 5.5, 10], [10, 20, 30], indexing="ij")).reshape(3, -1).T
    z = np.array([[f.code(v) for f, v in zip(FACTORS, row)] for row in grid])
    force = 8 + 2 * z[:, 0] - 1.5 * z[:, 1] + 3 * z[:, 0] ** 2 + z[:, 2] - z[:, 0] * z[:, 2] + rng.normal(0, 0.1, len(z))
    time = 1 + 0.3 * z[:, 1] - 0.2 * z[:, 2] + 0.1 * z[:, 1] ** 2 + rng.normal(0, 0.01, len(z))
    data = tmp_path / "data.csv"
    data.write_text("angle_deg,pull_mm_s,stalk_length_mm,force_N,time_s\n" + "".join(
        f"{a:g},{p:g},{s:g},{float(f)!r},{float(t)!r}\n" for (a, p, s), f, t in zip(grid, force, time)))
    fit = tmp_path / "fit.json"
    assert main(["fit", str(data), "--factors", "angle_deg,pull_mm_s,stalk_length_mm", "--response",
                 "force_N,time_s", "--json", str(fit), "-q"]) == 0
    return fit


def test_rsm_optimise_holds_a_factor_and_plots_the_free_ones(tmp_path, capsys):
    fit = _fit_file(tmp_path)
    out = tmp_path / "opt.json"
    assert main(["optimise", str(fit), "--goal", "force_N=min", "--goal", "time_s=min", "--goal",
                 "stalk_length_mm=equal:15", "--json", str(out), "-q"]) == 0
    data = json.loads(out.read_text())
    assert data["plot_factors"] == ["angle_deg", "pull_mm_s"]
    assert {s["factors"]["stalk_length_mm"] for s in data["solutions"]} == {15.0}
    goal = next(g for g in data["goals"] if g["name"] == "stalk_length_mm")
    assert goal["goal"] == "equal" and goal["value"] == 15.0 and goal["counted_in_D"] is False


def test_rsm_optimise_says_why_there_is_no_plot_when_one_factor_is_free(tmp_path, capsys):
    fit = _fit_file(tmp_path)
    assert main(["optimise", str(fit), "--goal", "force_N=min", "--goal", "angle_deg=equal:30", "--goal",
                 "stalk_length_mm=equal:15", "--json", str(tmp_path / "o.json"), "-q"]) == 0
    err = capsys.readouterr().err
    assert "note: no contour plot: fewer than two factors are free (angle_deg, stalk_length_mm held" in err
    assert not (tmp_path / "o_desirability.png").exists()
    assert main(["optimise", str(fit), "--goal", "force_N=min", "--goal", "stalk_length_mm=equal:15",
                 "--plot-factors", "angle_deg,stalk_length_mm", "--plot", str(tmp_path / "p.png"), "-q"]) == 2
    assert capsys.readouterr().err.strip() == ("rsm optimise: error: --plot-factors: stalk_length_mm is held at 15 "
                                               "by its equal goal; plot two free factors (angle_deg, pull_mm_s)")


def test_a_constraint_on_a_held_factor_becomes_one_on_the_free_ones():
    """angle_deg + stalk_length_mm <= 60 with the stalk held at 20 mm is angle_deg <= 40."""
    rng = np.random.default_rng(21)
    models = {"force_N": quadratic(rng, "force_N"), "time_s": quadratic(rng, "time_s")}
    goals = [GoalSpec("force_N", "minimize", -2.0, 2.0), GoalSpec("time_s", "maximize", -2.0, 2.0),
             GoalSpec("stalk_length_mm", "equal", None, None, 20.0)]
    problem = build_optimisation_problem(models, goals, constraints=["angle_deg + stalk_length_mm <= 60"])
    result = optimise(problem)
    assert all(s.factors["angle_deg"] <= 40 + 1e-6 for s in result.solutions)
    ev = Evaluator(problem)
    g = np.linspace(-1, 1, 301)
    za, zp = np.meshgrid(g, g)
    z = np.column_stack([za.ravel(), zp.ravel(), np.full(za.size, FACTORS[2].code(20.0))])
    z = z[FACTORS[0].decode(z[:, 0]) <= 40]
    assert result.best.overall >= float(ev.overall(z).max()) - 1e-6


def test_a_factor_held_at_the_edge_of_its_range_is_not_flagged_as_on_a_bound():
    problem = problem_for(8, 30.0)
    best = optimise(problem).best
    assert best.factors["stalk_length_mm"] == 30.0
    assert not any(flag.startswith("stalk_length_mm") for flag in best.on_bound)
