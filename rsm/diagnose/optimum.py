"""The optimum with the corrected models next to the one with the base models, through
``rsm.optimise`` (Derringer-Suich desirability).

A corrected model becomes a polynomial ``FittedModel`` the optimiser can read: added terms extend
its terms; added covariates, blocks and run-order drift are nuisance effects held at their average
over the data (folded into the intercept); a transform keeps the model on the transformed scale and
maps the response's goal through the (monotone) transform, so the desirability ramp is linear on
the transformed scale (an approximation, stated in the report). Predictions at the optimum are
always back in the response's units.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..fit.model import FittedModel
from ..terms import model_terms
from .candidates.transforms import forward, inverse
from .core import Corrected
from .linalg import lstsq_fit
from .select import design


@dataclass(frozen=True)
class OptimumComparison:
    """The best point under the base and the corrected models (factors in actual units)."""

    base: dict
    corrected: dict
    notes: tuple[str, ...]
    points: tuple = ()      # ({"factors", "predicted_base", "predicted_corrected"}, ...) for --at points

    def to_dict(self) -> dict:
        return {"base": self.base, "corrected": self.corrected, "at": list(self.points), "notes": list(self.notes)}


def polynomial_model(c: Corrected, which: str, factors) -> tuple[FittedModel, float | None, list[str]]:
    """(FittedModel in coded units, lambda or None, notes) for the base or the final structure."""
    p = c.problem
    st = c.base if which == "base" else c.final
    cands = p.candidates
    X = design(p.X0, cands, st)
    z = p.y - p.offset if st.lam is None else forward(p.y, st.lam)
    beta, resid, dfr, xtx_inv = lstsq_fit(X, z)
    sigma2 = float(resid @ resid) / dfr if dfr > 0 else float("nan")
    if p.model_mode:
        raise ValueError("the optimum comparison needs refit mode")
    base_terms = model_terms(len(p.factor_names), _order_of(p))
    terms = list(base_terms)
    keep = list(range(p.X0.shape[1]))
    coef = list(beta[: p.X0.shape[1]])
    notes = []
    pos = p.X0.shape[1]
    for i in st.indices:
        cand = cands[i]
        k = cand.k
        b = beta[pos: pos + k]
        if cand.kind == "term":
            terms.append(cand.term)
            keep.append(pos)
            coef.append(float(b[0]))
        else:
            mean_cols = cand.columns.mean(axis=0)
            coef[0] += float(b @ mean_cols)
            notes.append(f"{cand.kind} {cand.label} held at its average over the data")
        pos += k
    keep = np.array(keep)
    cov = sigma2 * xtx_inv[np.ix_(keep, keep)]
    model = FittedModel(p.response, tuple(factors), tuple(terms), np.array(coef), cov,
                        float(np.sqrt(sigma2)), int(dfr))
    return model, st.lam, notes


def _order_of(p) -> str:
    n = len(p.factor_names)
    for order in ("linear", "2fi", "quadratic", "cubic"):
        if len(model_terms(n, order)) + 1 == p.X0.shape[1]:
            return order
    raise ValueError("unknown base order")


def _map_goal(spec, lam):
    """A goal on the response mapped to the transformed scale (monotone; decreasing for lambda < 0)."""
    from ..optimise import GoalSpec
    if lam is None:
        return spec
    g = lambda v: float(forward(np.array([v]), lam)[0])  # noqa: E731
    lo, hi = g(spec.lower), g(spec.upper)
    t = g(spec.target) if spec.target is not None else None
    kind = spec.kind
    if lam < 0:
        lo, hi = hi, lo
        kind = {"minimize": "maximize", "maximize": "minimize"}.get(kind, kind)
    return GoalSpec(spec.name, kind, lo, hi, t)


def compare_optimum(corrected: dict, factors, goals, bounds=(), seed: int = 0, at=()) -> OptimumComparison:
    """Run the optimiser with the base models and with the corrected models.

    ``corrected`` maps response -> Corrected; ``goals`` are ``rsm.optimise.GoalSpec``; ``bounds``
    are ``rsm.optimise.Bound``."""
    from ..optimise import build_optimisation_problem, optimise
    from ..optimise.search import SearchSettings
    out, notes = {}, []
    points = [{"factors": dict(p), "predicted_base": {}, "predicted_corrected": {}} for p in at]
    for which in ("base", "final"):
        models, lams = {}, {}
        for name, c in corrected.items():
            m, lam, n = polynomial_model(c, which, factors)
            models[name], lams[name] = m, lam
            if which == "final":
                notes += [f"{name}: {x}" for x in n]
                if lam is not None:
                    notes.append(f"{name}: modelled on the Box-Cox lambda {lam:g} scale; its goal limits were "
                                 "mapped through the transform (desirability linear on that scale)")
        gs = [_map_goal(g, lams.get(g.name)) if g.name in lams else g for g in goals]
        res = optimise(build_optimisation_problem(models, gs, bounds=list(bounds)), SearchSettings(seed=seed))
        best = res.best
        x = np.array([[best.factors[f.name] for f in factors]])
        preds = {}
        for name, m in models.items():
            eta = float(m.predict(x)[0])
            preds[name] = eta if lams[name] is None else float(inverse(np.array([eta]), lams[name])[0])
        for pt in points:
            xp = np.array([[pt["factors"][f.name] for f in factors]], dtype=float)
            for name, m in models.items():
                eta = float(m.predict(xp)[0])
                v = eta if lams[name] is None else float(inverse(np.array([eta]), lams[name])[0])
                pt["predicted_base" if which == "base" else "predicted_corrected"][name] = v
        out["base" if which == "base" else "corrected"] = {
            "factors": {k: float(v) for k, v in best.factors.items()},
            "predicted": preds, "desirability": float(best.overall),
            "on_bound": list(best.on_bound)}
    return OptimumComparison(out["base"], out["corrected"], tuple(notes), tuple(points))
