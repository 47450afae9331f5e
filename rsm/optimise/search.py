"""The global search for the largest overall desirability D.

1. A scrambled Sobol sample (seeded) of the search box, plus its corners and centre, filtered
   by the constraints, is evaluated in one vectorised call.
2. The best distinct sample points and a few spread ones start a bounded local optimiser each
   (SLSQP, with the linear constraints).
3. scipy's differential evolution runs once over the whole box (seeded), and its result is
   polished locally too.
4. Candidates closer than ``merge_distance_coded`` (Euclidean, coded units) are merged, keeping
   the better; the rest are listed by D, then by margin (how deep inside the limits), best first.

All in coded units, so a tolerance means the same fraction of every factor's range.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, differential_evolution, minimize
from scipy.stats import qmc

from .evaluate import Evaluator
from .problem import OptimisationProblem

FEAS_TOL = 1e-9  # constraint slack (coded units) that still counts as satisfied


@dataclass(frozen=True)
class SearchSettings:
    """How hard to search. ``seed`` fixes every random choice."""

    seed: int = 0
    sobol_points_log2: int = 10       # 1024 sample points
    n_starts: int = 8                 # local starts from the best distinct sample points
    n_spread_starts: int = 4          # extra starts spread over the sample, whatever their D
    differential_evolution: bool = True
    de_maxiter: int = 60
    de_popsize: int = 12
    merge_distance_coded: float = 0.1
    max_solutions: int = 10


@dataclass(frozen=True)
class CandidateOptimum:
    z_coded: np.ndarray
    overall: float
    margin: float
    source: str


def _feasible(z, A, b) -> np.ndarray:
    if A.shape[0] == 0:
        return np.ones(len(z), dtype=bool)
    return np.all(z @ A.T <= b + FEAS_TOL, axis=1)


def _sample(box, A, b, settings: SearchSettings) -> np.ndarray:
    k = box.shape[0]
    sobol = qmc.Sobol(d=k, scramble=True, seed=settings.seed).random_base2(settings.sobol_points_log2)
    pts = [qmc.scale(sobol, box[:, 0], box[:, 1])]
    if k <= 6:  # corners matter: desirability optima of quadratic models sit on bounds often
        grid = np.array(np.meshgrid(*[box[j] for j in range(k)], indexing="ij")).reshape(k, -1).T
        pts.append(grid)
    pts.append(box.mean(axis=1)[None, :])
    z = np.vstack(pts)
    return z[_feasible(z, A, b)]


def _pick_starts(z, f, settings: SearchSettings, rng) -> list[np.ndarray]:
    order = np.argsort(f, kind="stable")
    starts: list[np.ndarray] = []
    for i in order:
        if len(starts) >= settings.n_starts:
            break
        if all(np.linalg.norm(z[i] - s) > settings.merge_distance_coded for s in starts):
            starts.append(z[i])
    if len(z) and settings.n_spread_starts:
        extra = rng.choice(len(z), size=min(settings.n_spread_starts, len(z)), replace=False)
        starts.extend(z[i] for i in extra)
    return starts


def _local(ev: Evaluator, z0, box, A, b):
    """Bounded local descent of the penalised objective with its analytic gradient. SLSQP rather
    than L-BFGS-B: profiled on the paper's problem, L-BFGS-B's line searches kept failing at the
    kinks of d and a start cost several times as long."""
    cons = [{"type": "ineq", "fun": lambda z: b - A @ z, "jac": lambda z: -A}] if A.shape[0] else []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # kinks of d at the limits upset line searches; the result still counts
        res = minimize(ev.objective_grad, z0, jac=True, method="SLSQP", bounds=[tuple(r) for r in box],
                       constraints=cons, options={"maxiter": 200, "ftol": 1e-12})
    return np.clip(res.x, box[:, 0], box[:, 1])


T_MIN = 1e-12


def _polish(ev: Evaluator, z0, box, A, b):
    """Maximise D in epigraph form, which is smooth where D itself has kinks (a response crossing
    the limit where its d reaches 1): maximise sum_i w_i log t_i over (z, t) subject to
    t_i**(1/r) <= each ramp of goal i, in_range goals inside their limits, A z <= b, z in the box.
    At the solution t_i = d_i(z), so the objective is log D. Returns z."""
    k = ev.n_factors
    idx = np.flatnonzero(ev.counted)
    if len(idx) == 0:
        return np.asarray(z0, dtype=float)
    _, d0 = ev.desirability(np.asarray(z0)[None, :])
    t0 = np.clip(d0[0, idx], T_MIN, 1.0)
    w = ev.w[idx]
    tpos = np.full(len(ev.counted), -1)
    tpos[idx] = np.arange(len(idx))
    # one row per ramp that can bind: rising ramps, falling ramps, then in_range limits
    ramp_goal = np.concatenate([idx[ev.a1[idx] != 0.0], idx[ev.a2[idx] != 0.0]])
    n_rise = int(np.count_nonzero(ev.a1[idx] != 0.0))
    c = np.concatenate([ev.c1, ev.c2])[np.concatenate([ramp_goal[:n_rise], ramp_goal[n_rise:] + len(ev.counted)])]
    a = np.concatenate([ev.a1[ramp_goal[:n_rise]], ev.a2[ramp_goal[n_rise:]]])
    inv_r = 1.0 / np.concatenate([ev.r1[ramp_goal[:n_rise]], ev.r2[ramp_goal[n_rise:]]])
    tcol = tpos[ramp_goal]
    gated = np.flatnonzero(ev.gated)
    n_u = k + len(idx)
    n_rows = len(ramp_goal) + 2 * len(gated) + A.shape[0]
    jac_rows = np.zeros((n_rows, n_u))
    jac_rows[len(ramp_goal) + 2 * len(gated):, :k] = -A
    r_ramp = np.arange(len(ramp_goal))

    def fun(u):
        t = u[k:]
        return -float(w @ np.log(t)), np.concatenate([np.zeros(k), -w / t])

    def cons_fun(u):
        v, _ = ev.values_jac(u[:k])
        t = u[k:]
        parts = [c + a * v[ramp_goal] - t[tcol] ** inv_r, v[gated] - ev.lo[gated], ev.hi[gated] - v[gated]]
        if A.shape[0]:
            parts.append(b - A @ u[:k])
        return np.concatenate(parts)

    def cons_jac(u):
        _, J = ev.values_jac(u[:k])
        t = u[k:]
        jac = jac_rows.copy()
        n_r = len(ramp_goal)
        jac[:n_r, :k] = a[:, None] * J[ramp_goal]
        jac[r_ramp, k + tcol] = -inv_r * t[tcol] ** (inv_r - 1.0)
        jac[n_r:n_r + len(gated), :k] = J[gated]
        jac[n_r + len(gated):n_r + 2 * len(gated), :k] = -J[gated]
        return jac

    u0 = np.concatenate([np.asarray(z0, dtype=float), t0])
    bounds = [tuple(r) for r in box] + [(T_MIN, 1.0)] * len(idx)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = minimize(fun, u0, jac=True, method="SLSQP", bounds=bounds,
                       constraints=[{"type": "ineq", "fun": cons_fun, "jac": cons_jac}],
                       options={"maxiter": 200, "ftol": 1e-14})
    return np.clip(res.x[:k], box[:, 0], box[:, 1])


def _improve(ev: Evaluator, z0, box, A, b):
    """From a point where D > 0, the epigraph polish; from one where D = 0, first a descent of
    the violation to reach D > 0. Keeps whichever point is best (never worse than z0)."""
    best = np.asarray(z0, dtype=float)
    best_f = float(ev.objective(best[None, :])[0])
    trials = []
    if best_f >= 0:
        z1 = _local(ev, best, box, A, b)
        trials.append(z1)
        if float(ev.objective(z1[None, :])[0]) < 0:
            trials.append(_polish(ev, z1, box, A, b))
    else:
        trials.append(_polish(ev, best, box, A, b))
    for z in trials:
        if not _feasible(z[None, :], A, b)[0]:
            continue
        f = float(ev.objective(z[None, :])[0])
        if f < best_f:
            best, best_f = z, f
    return best


def _de(ev: Evaluator, box, A, b, settings: SearchSettings):
    kwargs = {}
    if A.shape[0]:
        kwargs["constraints"] = LinearConstraint(A, -np.inf, b)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = differential_evolution(
            lambda zt: ev.objective(np.atleast_2d(zt.T)), Bounds(box[:, 0], box[:, 1]),
            seed=settings.seed, maxiter=settings.de_maxiter, popsize=settings.de_popsize, tol=1e-10,
            init="sobol", polish=False, vectorized=True, updating="deferred", **kwargs)
    return res.x


class HeldFactors:
    """An Evaluator seen over the free factors only: the factors an ``equal`` goal holds are fixed
    at their coded values, so the search (Sobol sample, local starts, differential evolution)
    works in the free coordinates, and ``embed`` gives the full point back. Gradients and
    Jacobians are the full ones' free columns."""

    def __init__(self, ev: Evaluator, free: np.ndarray, z_full: np.ndarray):
        self._ev, self.free, self._z = ev, free, np.asarray(z_full, dtype=float)
        self.n_factors = len(free)

    def __getattr__(self, name):   # the goal tables (counted, w, c1, a1, ...) are the full evaluator's
        return getattr(self._ev, name)

    def embed(self, z) -> np.ndarray:
        z = np.atleast_2d(np.asarray(z, dtype=float))
        full = np.tile(self._z, (len(z), 1))
        full[:, self.free] = z
        return full

    def objective(self, z):
        return self._ev.objective(self.embed(z))

    def overall(self, z):
        return self._ev.overall(self.embed(z))

    def desirability(self, z):
        return self._ev.desirability(self.embed(z))

    def margin(self, z):
        return self._ev.margin(self.embed(z))

    def values_jac(self, z1):
        v, J = self._ev.values_jac(self.embed(z1)[0])
        return v, J[:, self.free]

    def objective_grad(self, z1):
        f, g = self._ev.objective_grad(self.embed(z1)[0])
        return f, g[self.free]


def search(problem: OptimisationProblem, settings: SearchSettings = SearchSettings(),
           evaluator: Evaluator | None = None) -> tuple[list[CandidateOptimum], dict]:
    """Distinct local optima of D, best first, and facts about the sample (for plateau reports).
    Factors held by an equal goal stay at their value; the search moves the others."""
    ev = evaluator or Evaluator(problem)
    if problem.fixed_factors:
        full_box = problem.box_coded()
        A_full, b_full = problem.constraints_coded()
        held = np.array([n in problem.fixed_factors for n in problem.factor_names])
        free = np.flatnonzero(~held)
        z_held = full_box[:, 0].copy()
        if not len(free):   # every factor held: the one point there is
            D = ev.overall(z_held[None, :])
            return ([CandidateOptimum(z_held, float(D[0]), float(ev.margin(z_held[None, :])[0]), "held")],
                    {"sample_points": 1, "sample_fraction_at_best": 1.0})
        reduced = HeldFactors(ev, free, z_held)
        found, info = _search(reduced, full_box[free], A_full[:, free], b_full - A_full[:, held] @ z_held[held],
                              settings)
        return [CandidateOptimum(reduced.embed(c.z_coded)[0], c.overall, c.margin, c.source) for c in found], info
    A, b = problem.constraints_coded()
    return _search(ev, problem.bounds_coded(), A, b, settings)


def _search(ev, box, A, b, settings: SearchSettings) -> tuple[list[CandidateOptimum], dict]:
    """The search of ``search`` over ``box`` (coded) with A z <= b, on an Evaluator (or HeldFactors)."""
    rng = np.random.default_rng(settings.seed)

    z = _sample(box, A, b, settings)
    if len(z) == 0:  # a thin feasible set the sample missed: start from a feasible LP point
        from scipy.optimize import linprog
        res = linprog(np.zeros(box.shape[0]), A_ub=A, b_ub=b, bounds=[tuple(r) for r in box], method="highs")
        z = res.x[None, :]
    f = ev.objective(z)

    points = [(_improve(ev, s0, box, A, b), "multistart") for s0 in _pick_starts(z, f, settings, rng)]
    if settings.differential_evolution:
        zde = _de(ev, box, A, b, settings)
        points.append((zde, "differential_evolution"))
        points.append((_improve(ev, zde, box, A, b), "differential_evolution+local"))
    # the best sample point stays a candidate, so the result is never worse than the sample
    points.append((z[int(np.argmin(f))], "sample"))

    zs = np.array([p for p, _ in points])
    sources = np.array([s for _, s in points])
    keep = _feasible(zs, A, b)
    D = ev.overall(zs)
    if (D[keep] > 0).any():  # once some point is desirable, points with D = 0 are no solutions
        keep &= D > 0
    zs, sources, D = zs[keep], sources[keep], D[keep]
    m = ev.margin(zs)
    # best first: by the objective (-D where D > 0, else the violation of the limits), then by margin
    order = np.lexsort((-m, np.round(ev.objective(zs), 12)))
    merged: list[CandidateOptimum] = []
    for i in order:
        if all(np.linalg.norm(zs[i] - c.z_coded) > settings.merge_distance_coded for c in merged):
            merged.append(CandidateOptimum(zs[i].copy(), float(D[i]), float(m[i]), str(sources[i])))
    best = merged[0].overall if merged else 0.0
    Ds = ev.overall(z)
    info = {
        "sample_points": int(len(z)),
        # share of the sample where D is (numerically) as high as the best found: > one point
        # means a plateau, and the listed solution is one representative of it
        "sample_fraction_at_best": float(np.mean(Ds >= best - 1e-9)) if len(z) else 0.0,
    }
    return merged[: settings.max_solutions], info
