"""Vectorised evaluation of a problem at points in coded units: responses, individual and overall
desirability, the objective the search minimises, and their gradients.

Every goal's desirability is written in one form so all goals are evaluated together:
``d = min(rise**r1, fall**r2)`` with ``rise = clip(c1 + a1*v, 0, 1)`` and
``fall = clip(c2 + a2*v, 0, 1)``; ``minimize`` has a constant rise of 1, ``maximize`` a
constant fall of 1, ``target`` both ramps, and ``in_range`` none but a 0/1 gate. This is the
same function as :mod:`rsm.optimise.desirability` (the tests check one against the other).
"""
from __future__ import annotations

import numpy as np
from scipy.special import expit  # the C library's exp, as rsm.fit.logit: the same on every CPU

from .problem import OptimisationProblem, poe_response

CHUNK = 100_000  # points per block when evaluating large grids (bounds memory)


class Evaluator:
    """Evaluates every model at once: the union of the models' terms gives one model matrix and
    a coefficient matrix with one column per response (zeros where a model lacks a term)."""

    def __init__(self, problem: OptimisationProblem):
        self.problem = problem
        k = len(problem.factors)
        terms: list[tuple[int, ...]] = []
        for m in problem.models:
            for t in m.terms:
                if t not in terms:
                    terms.append(t)
        self.terms = terms
        coef = np.zeros((len(terms) + 1, len(problem.models)))
        for j, m in enumerate(problem.models):
            coef[0, j] = m.coef_coded[0]
            for t, c in zip(m.terms, m.coef_coded[1:]):
                coef[1 + terms.index(t), j] += c
        self.coef = coef
        # models fitted on the logit scale (rsm.fit.logit): their linear predictor is mapped to the share
        self.logit = np.array([getattr(m, "scale", "identity") == "logit" for m in problem.models], dtype=bool)
        self.powers = np.array([(0,) * k] + terms, dtype=float)          # (T, k) incl. intercept
        self.centre = np.array([f.centre for f in problem.factors])
        self.half = np.array([f.half_range for f in problem.factors])
        self.n_factors = k
        resp = problem.response_names
        fac = problem.factor_names
        n_resp = len(resp)
        goals = problem.goals
        # goal variables: the responses, then the factors, then each POE goal's propagation of error
        poe_goals = [g.name for g in goals if poe_response(g.name)]
        self.goal_cols = np.array([(fac.index(g.name) + n_resp) if g.on_factor else
                                   (n_resp + k + poe_goals.index(g.name)) if poe_response(g.name) else
                                   resp.index(g.name) for g in goals], dtype=int)
        by_response = {m.response: m for m in problem.models}
        self.poe_models = [by_response[poe_response(n)] for n in poe_goals]
        sd = dict(problem.factor_sd)
        self.poe_sd_coded = np.array([sd.get(f.name, 0.0) / f.half_range for f in problem.factors])
        self.importance = np.array([g.importance for g in goals], dtype=float)
        self.counted = np.array([g.counted for g in goals], dtype=bool)
        total = self.importance[self.counted].sum()
        self.w = np.where(self.counted, self.importance / total if total else 0.0, 0.0)
        g = len(goals)
        self.c1, self.a1, self.c2, self.a2 = (np.zeros(g) for _ in range(4))
        self.r1 = np.array([x.weight_low for x in goals], dtype=float)
        self.r2 = np.array([x.weight_low if x.kind != "target" else x.weight_high for x in goals], dtype=float)
        self.lo = np.array([x.lower for x in goals], dtype=float)
        self.hi = np.array([x.upper for x in goals], dtype=float)
        self.span = self.hi - self.lo
        self.gated = np.array([x.gated for x in goals], dtype=bool)
        self.viol_below = np.array([x.kind != "minimize" for x in goals], dtype=bool)
        self.viol_above = np.array([x.kind != "maximize" for x in goals], dtype=bool)
        for i, x in enumerate(goals):
            if x.kind == "minimize":
                self.c1[i] = 1.0
                self.c2[i], self.a2[i] = x.upper / (x.upper - x.lower), -1.0 / (x.upper - x.lower)
            elif x.kind == "maximize":
                self.c1[i], self.a1[i] = -x.lower / (x.upper - x.lower), 1.0 / (x.upper - x.lower)
                self.c2[i] = 1.0
            elif x.kind == "target":
                self.c1[i], self.a1[i] = -x.lower / (x.target - x.lower), 1.0 / (x.target - x.lower)
                self.c2[i], self.a2[i] = x.upper / (x.upper - x.target), -1.0 / (x.upper - x.target)
            else:
                self.c1[i] = self.c2[i] = 1.0
        # tables for values_jac: integer powers per term and factor
        self._P = self.powers.astype(int)
        self._rows = np.arange(k)[None, :]
        self._pw = np.arange(int(self._P.max()) + 1, dtype=float)[None, :]
        self._diag = np.arange(k)
        self._half_diag = np.diag(self.half)

    # ---- points -------------------------------------------------------------------------
    def decode(self, z) -> np.ndarray:
        return self.centre + self.half * np.atleast_2d(np.asarray(z, dtype=float))

    def encode(self, x_actual) -> np.ndarray:
        return (np.atleast_2d(np.asarray(x_actual, dtype=float)) - self.centre) / self.half

    # ---- values ---------------------------------------------------------------------------
    def responses(self, z) -> np.ndarray:
        """Predicted means (n_points, n_responses) at coded points z (n_points, n_factors)."""
        y = self._linear(z)
        if self.logit.any():
            y[:, self.logit] = expit(y[:, self.logit])
        return y

    def _linear(self, z) -> np.ndarray:
        z = np.atleast_2d(np.asarray(z, dtype=float))
        if len(z) <= 8:  # few points: one broadcast power is cheaper than a loop over terms
            return np.prod(z[:, None, :] ** self.powers[None, :, :], axis=2) @ self.coef
        if len(z) > CHUNK:
            return np.vstack([self._linear(z[i:i + CHUNK]) for i in range(0, len(z), CHUNK)])
        return self._monomials(z) @ self.coef

    def _monomials(self, z) -> np.ndarray:
        """The model matrix (n_points, n_terms + 1), from cached powers of each factor: the same
        columns as rsm.terms.model_matrix, with one multiplication per extra factor of a term."""
        cache: dict[tuple[int, int], np.ndarray] = {}

        def power(j, p):
            if (j, p) not in cache:
                cache[(j, p)] = z[:, j] if p == 1 else power(j, p - 1) * z[:, j]
            return cache[(j, p)]

        M = np.empty((len(z), len(self._P)))
        for t, row in enumerate(self._P):
            cols = [power(j, int(p)) for j, p in enumerate(row) if p]
            if not cols:
                M[:, t] = 1.0
            elif len(cols) == 1:
                M[:, t] = cols[0]
            else:
                np.multiply(cols[0], cols[1], out=M[:, t])
                for c in cols[2:]:
                    M[:, t] *= c
        return M

    def poe(self, z) -> np.ndarray:
        """The propagation of error of each POE goal's response (n_points, n_poe_goals): the sd of one
        run at z when the factors err by the problem's factor_sd (rsm.fit.poe)."""
        from ..fit.poe import transmitted_variance
        z = np.atleast_2d(np.asarray(z, dtype=float))
        return np.column_stack([np.sqrt(transmitted_variance(m, z, self.poe_sd_coded) + m.sigma ** 2)
                                for m in self.poe_models])

    def values(self, z) -> np.ndarray:
        """Value of each goal's variable (n_points, n_goals), in its actual units."""
        z = np.atleast_2d(np.asarray(z, dtype=float))
        parts = [self.responses(z), self.decode(z)] + ([self.poe(z)] if self.poe_models else [])
        return np.hstack(parts)[:, self.goal_cols]   # the search's hot path: no POE work without a POE goal

    def _ramps(self, v):
        rise = np.clip(self.c1 + self.a1 * v, 0.0, 1.0)
        fall = np.clip(self.c2 + self.a2 * v, 0.0, 1.0)
        gate = np.where(self.gated, (v >= self.lo) & (v <= self.hi), True)
        return rise, fall, gate

    def individual(self, v) -> np.ndarray:
        rise, fall, gate = self._ramps(v)
        return np.minimum(rise ** self.r1, fall ** self.r2) * gate

    def _overall_from(self, d) -> np.ndarray:
        gate = np.all(d[:, self.gated] > 0, axis=1) if self.gated.any() else np.ones(len(d), dtype=bool)
        if not self.counted.any():
            return gate.astype(float)
        with np.errstate(divide="ignore"):
            return gate * np.exp(np.log(d[:, self.counted]) @ self.w[self.counted])

    def desirability(self, z) -> tuple[np.ndarray, np.ndarray]:
        """(D (n_points,), d (n_points, n_goals)) at coded points."""
        d = self.individual(self.values(z))
        return self._overall_from(d), d

    def overall(self, z) -> np.ndarray:
        z = np.atleast_2d(np.asarray(z, dtype=float))
        if len(z) > CHUNK:
            return np.concatenate([self.overall(z[i:i + CHUNK]) for i in range(0, len(z), CHUNK)])
        return self.desirability(z)[0]

    def _violation(self, v) -> np.ndarray:
        below = np.where(self.viol_below, np.maximum(self.lo - v, 0.0), 0.0)
        above = np.where(self.viol_above, np.maximum(v - self.hi, 0.0), 0.0)
        return ((below + above) / self.span).sum(axis=1)

    def objective(self, z) -> np.ndarray:
        """What the search minimises: -D where D > 0; where D = 0, the summed violation of the
        limits (>= 0), so the search has a slope to climb out of the region where D is flat zero.
        The two pieces meet continuously at D = 0."""
        v = self.values(z)
        D = self._overall_from(self.individual(v))
        return np.where(D > 0, -D, self._violation(v))

    def margin(self, z) -> np.ndarray:
        """Smallest unclipped margin inside the desirable side over the goals that count (ties only)."""
        v = self.values(z)
        cols = [g.margin(v[:, i]) for i, g in enumerate(self.problem.goals) if g.counted]
        return np.min(np.column_stack(cols), axis=1) if cols else np.zeros(len(v))

    # ---- gradients at one point -----------------------------------------------------------
    def values_jac(self, z1) -> tuple[np.ndarray, np.ndarray]:
        """Goal values (n_goals,) and their Jacobian (n_goals, n_factors) at one coded point."""
        z1 = np.asarray(z1, dtype=float)
        k = self.n_factors
        zp = z1[:, None] ** self._pw                        # (k, max_power + 1): z_j ** p
        dzp = self._pw * np.hstack([np.zeros((k, 1)), zp[:, :-1]])  # d/dz_j: p z_j ** (p - 1)
        G = zp[self._rows, self._P]                          # (T, k) factor-wise powers
        mono = np.prod(G, axis=1)
        G3 = np.broadcast_to(G, (k,) + G.shape).copy()       # (k, T, k); swap in one derivative
        G3[self._diag, :, self._diag] = dzp[self._rows, self._P].T
        dmono = np.prod(G3, axis=2).T                        # (T, k)
        y = mono @ self.coef
        dy = self.coef.T @ dmono                             # (R, k)
        if self.logit.any():                                 # chain rule: dp/deta = p (1 - p)
            p = expit(y[self.logit])
            dy[self.logit] *= (p * (1 - p))[:, None]
            y = y.copy()
            y[self.logit] = p
        x = self.centre + self.half * z1
        poe, dpoe = self._poe_jac(z1)
        vals = np.concatenate([y, x, poe])[self.goal_cols]
        jac = np.vstack([dy, self._half_diag, dpoe])[self.goal_cols]
        return vals, jac

    def _poe_jac(self, z1, step: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
        """The POE goals' values and their Jacobian at one coded point, by central differences (the
        POE is smooth wherever it is defined; the search needs only its slope)."""
        k = self.n_factors
        if not self.poe_models:
            return np.zeros(0), np.zeros((0, k))
        shifted = np.vstack([z1, z1 + step * np.eye(k), z1 - step * np.eye(k)])
        p = self.poe(shifted)
        return p[0], ((p[1:k + 1] - p[k + 1:]) / (2 * step)).T

    def objective_grad(self, z1) -> tuple[float, np.ndarray]:
        """The objective and its gradient at one point (one-sided where d has a kink)."""
        v, J = self.values_jac(z1)
        rise_raw = self.c1 + self.a1 * v
        fall_raw = self.c2 + self.a2 * v
        rise, fall = np.clip(rise_raw, 0.0, 1.0), np.clip(fall_raw, 0.0, 1.0)
        gate = np.where(self.gated, (v >= self.lo) & (v <= self.hi), True)
        d = np.minimum(rise ** self.r1, fall ** self.r2) * gate
        D = float(self._overall_from(d[None, :])[0])
        if D > 0:
            use_rise = rise ** self.r1 <= fall ** self.r2
            ramp = np.where(use_rise, rise, fall)
            slope = np.where(use_rise, self.a1, self.a2)
            r = np.where(use_rise, self.r1, self.r2)
            inside = (ramp > 0) & (np.where(use_rise, rise_raw, fall_raw) < 1.0)
            dlogd_dv = np.where(inside & self.counted, r * slope / np.where(ramp > 0, ramp, 1.0), 0.0)
            grad = D * ((self.w * dlogd_dv) @ J)
            return -D, -grad
        below = self.viol_below & (v < self.lo)
        above = self.viol_above & (v > self.hi)
        viol = float(((np.where(below, self.lo - v, 0) + np.where(above, v - self.hi, 0)) / self.span).sum())
        dv = (np.where(above, 1.0, 0.0) - np.where(below, 1.0, 0.0)) / self.span
        return viol, dv @ J
