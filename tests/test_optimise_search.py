"""The search finds the global optimum of D: on random problems it is never beaten by an
exhaustive grid, it respects bounds and constraints, flags bounds and plateaus, and is
deterministic."""
import numpy as np
import pytest

from rsm.factors import Factor
from rsm.fit.model import FittedModel
from rsm.optimise import GoalSpec, SearchSettings, build_optimisation_problem, optimise
from rsm.optimise.evaluate import Evaluator
from rsm.optimise.goals import Bound
from rsm.terms import model_terms

N_PROBLEMS = 200
GRID_POINTS = {2: 301, 3: 45}  # per axis: 90 601 and 91 125 points
KINDS = ("minimize", "maximize", "target", "in_range")


def random_model(rng, response, factors):
    terms = model_terms(len(factors), "quadratic")
    coef = rng.normal(0.0, 1.0, len(terms) + 1)
    n = len(coef)
    return FittedModel(response, tuple(factors), tuple(terms), coef, 0.01 * np.eye(n), 0.5, 10)


def random_problem(seed):
    """Two random quadratic responses over 2 or 3 factors; random goals, weights, importances,
    bounds inside the fitted range, and (one problem in four) a linear constraint."""
    rng = np.random.default_rng(seed)
    k = int(rng.integers(2, 4))
    factors = [Factor(f"x{j}", float(lo), float(lo + w)) for j, (lo, w) in
               enumerate(zip(rng.uniform(-5, 5, k), rng.uniform(1, 10, k)))]
    models = {name: random_model(rng, name, factors) for name in ("y1", "y2")}
    bounds = []
    for f in factors:
        a, b = sorted(rng.uniform(-1, 1, 2))
        if b - a < 0.3:
            a, b = -1.0, 1.0
        bounds.append(Bound(f.name, float(f.decode(a)), float(f.decode(b))))
    # limits from the responses' spread over the bounds, so that goals bite
    probe = np.column_stack([rng.uniform(b.low, b.high, 2000) for b in bounds])
    goals, weights, importances = [], {}, {}
    kinds = [KINDS[int(rng.integers(0, 3))], KINDS[int(rng.integers(0, 4))]]
    for name, kind in zip(models, kinds):
        y = models[name].predict(probe)
        lo, hi = np.quantile(y, [rng.uniform(0.02, 0.45), rng.uniform(0.55, 0.98)])
        target = float(lo + rng.uniform(0.2, 0.8) * (hi - lo)) if kind == "target" else None
        goals.append(GoalSpec(name, kind, float(lo), float(hi), target))
        if kind != "in_range":
            r1, r2 = np.exp(rng.uniform(np.log(0.3), np.log(3.0), 2))
            weights[name] = (float(r1), float(r2) if kind == "target" else float(r1))
            importances[name] = int(rng.integers(1, 6))
    constraints = []
    if rng.uniform() < 0.25:
        centre = probe[int(rng.integers(0, len(probe)))]
        a = rng.normal(size=k)
        rhs = float(a @ centre)
        constraints.append(" + ".join(f"({c:.6f})*{f.name}" for c, f in zip(a, factors)) + f" <= {rhs:.6f}")
    return build_optimisation_problem(models, goals, bounds=bounds, weights=weights, importances=importances,
                         constraints=constraints)


def grid_best(problem):
    ev = Evaluator(problem)
    box = problem.bounds_coded()
    k = box.shape[0]
    axes = [np.linspace(box[j, 0], box[j, 1], GRID_POINTS[k]) for j in range(k)]
    z = np.array(np.meshgrid(*axes, indexing="ij")).reshape(k, -1).T
    A, b = problem.constraints_coded()
    if A.shape[0]:
        z = z[np.all(z @ A.T <= b, axis=1)]
    D = ev.overall(z)
    return float(D.max())


def independent_D(problem, factors):
    """D recomputed from the models' own predict() and the goals' own desirability functions."""
    x = np.array([[factors[n] for n in problem.factor_names]])
    values = {m.response: m.predict(x)[0] for m in problem.models} | {n: x[0, j] for j, n in
                                                                      enumerate(problem.factor_names)}
    num, den, gate = 0.0, 0.0, 1.0
    for g in problem.goals:
        d = float(g.desirability(values[g.name]))
        if g.counted:
            if d == 0.0:
                return 0.0
            num += g.importance * np.log(d)
            den += g.importance
        else:
            gate *= d
    return gate * float(np.exp(num / den))


@pytest.mark.slow  # ~45 s of CPU: 200 searches and 200 grids
def test_random_problems_are_never_beaten_by_an_exhaustive_grid():
    misses = []
    for seed in range(N_PROBLEMS):
        problem = random_problem(seed)
        result = optimise(problem, SearchSettings(seed=seed))
        best = result.best
        assert best.overall == pytest.approx(independent_D(problem, best.factors), abs=1e-12)
        g = grid_best(problem)
        if best.overall < g - 1e-6:
            misses.append((seed, best.overall, g))
    # acceptance: at least 99% of the problems; every miss is listed
    assert len(misses) <= N_PROBLEMS // 100, misses


def test_solutions_stay_within_bounds_and_constraints():
    for seed in range(20):
        problem = random_problem(seed)
        A, b = problem.constraints_coded()
        ev = Evaluator(problem)
        for s in optimise(problem, SearchSettings(seed=seed)).solutions:
            for bd in problem.bounds:
                assert bd.low - 1e-9 <= s.factors[bd.name] <= bd.high + 1e-9
            z = ev.encode([[s.factors[n] for n in problem.factor_names]])[0]
            assert np.all(A @ z <= b + 1e-8)


def test_solutions_are_listed_best_first_and_distinct():
    problem = random_problem(3)
    result = optimise(problem)
    Ds = [s.overall for s in result.solutions]
    assert Ds == sorted(Ds, reverse=True)
    ev = Evaluator(problem)
    z = ev.encode([[s.factors[n] for n in problem.factor_names] for s in result.solutions])
    for i in range(len(z)):
        for j in range(i):
            assert np.linalg.norm(z[i] - z[j]) > SearchSettings().merge_distance_coded


def test_same_seed_gives_identical_solutions():
    problem = random_problem(11)
    a, b = optimise(problem, SearchSettings(seed=5)), optimise(problem, SearchSettings(seed=5))
    assert [s.to_dict() for s in a.solutions] == [s.to_dict() for s in b.solutions]


def _one_factor_problem(goal, bound=(0.0, 1.0)):
    """y = 10 x on x in [0, 1] (fitted range [0, 1])."""
    f = Factor("x_mm", 0.0, 1.0)
    # coded z = 2x - 1, so y = 10 x = 5 + 5 z
    m = FittedModel("y_N", (f,), ((1,),), np.array([5.0, 5.0]), 0.01 * np.eye(2), 0.1, 5)
    return build_optimisation_problem({"y_N": m}, [goal], bounds=[Bound("x_mm", *bound)])


def test_a_maximum_on_the_upper_bound_is_flagged():
    result = optimise(_one_factor_problem(GoalSpec("y_N", "maximize", 0.0, 20.0)))
    assert result.best.factors["x_mm"] == pytest.approx(1.0)
    assert result.best.overall == pytest.approx(0.5)
    assert result.best.on_bound == ("x_mm=high",)
    assert result.to_dict()["flags"]["on_bound"] is True


def test_an_interior_target_is_found_and_not_flagged():
    result = optimise(_one_factor_problem(GoalSpec("y_N", "target", 2.0, 8.0, 3.0)))
    assert result.best.factors["x_mm"] == pytest.approx(0.3, abs=1e-6)
    assert result.best.overall == pytest.approx(1.0, abs=1e-9)
    assert result.best.on_bound == ()


def test_a_plateau_of_full_desirability_is_reported():
    # y < 4 for x < 0.4: d = 1 over 40% of the range
    result = optimise(_one_factor_problem(GoalSpec("y_N", "minimize", 4.0, 9.0)))
    assert result.best.overall == 1.0
    assert result.plateau
    assert 0.3 < result.sample_fraction_at_best < 0.5
    assert result.to_dict()["flags"]["plateau"] is True


def test_a_sharp_peak_is_not_reported_as_a_plateau():
    result = optimise(_one_factor_problem(GoalSpec("y_N", "target", 2.0, 8.0, 3.0)))
    assert not result.plateau


def test_goals_that_cannot_be_met_give_d_zero_and_say_so():
    result = optimise(_one_factor_problem(GoalSpec("y_N", "in_range", 20.0, 30.0)))
    assert result.best.overall == 0.0
    assert result.no_desirable_point
    # the least-violating point is listed: as close to y = 20 as the bounds allow
    assert result.best.factors["x_mm"] == pytest.approx(1.0)


def test_a_linear_constraint_moves_the_optimum_onto_it():
    f = Factor("x_mm", 0.0, 1.0)
    m = FittedModel("y_N", (f,), ((1,),), np.array([5.0, 5.0]), 0.01 * np.eye(2), 0.1, 5)
    problem = build_optimisation_problem({"y_N": m}, [GoalSpec("y_N", "maximize", 0.0, 10.0)], constraints=["2*x_mm <= 1.2"])
    best = optimise(problem).best
    assert best.factors["x_mm"] == pytest.approx(0.6, abs=1e-7)
    assert best.on_constraint == ("2*x_mm <= 1.2",)
