"""Propagation of error: how much a response varies at a setting when the factors themselves are
not held exactly (Design-Expert's POE; Myers, Montgomery & Anderson-Cook, *Response Surface
Methodology*, sec. 10.6 on robust design).

A picking robot does not reach its angle exactly, nor hold its speeds. With each factor off its
setting by an independent normal error of standard deviation ``sd_i`` (actual units), a fitted
polynomial y(x) moves by ``g·e + ½ e·H·e`` to second order (g its gradient, H its Hessian at x), so

    Var(y) = Σ g_i² sd_i² + ½ Σ_ij H_ij² sd_i² sd_j²,

exact for a model of order at most two (the cubic's third-order terms are left out). The POE adds
the residual variance, the spread the model leaves even at exact settings:

    POE = sqrt(Var(y) + σ²).

A setting where the surface is flat transmits little of the factors' error: where two settings
predict the same mean, the one with the smaller POE is the more robust posture.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import RsmInputError


@dataclass(frozen=True)
class PropagatedError:
    """One response at one setting: the POE and what it is made of (response units)."""

    response: str
    poe: float                    # sqrt(from the factors + residual), the sd of one run there
    from_factors_sd: float        # sqrt(Var(y)) from the factors' errors alone
    residual_sd: float            # the fit's sigma
    first_order_share: dict       # factor -> share of Var(y) from its own slope (g_i² sd_i² / Var(y))

    @property
    def curvature_share(self) -> float:
        """The share of Var(y) from the curvature (the Hessian term): all of it where every slope is zero."""
        return max(0.0, 1.0 - sum(self.first_order_share.values())) if self.from_factors_sd > 0 else 0.0


def coded_gradient_hessian(model, z) -> tuple[np.ndarray, np.ndarray]:
    """The model's gradient (n, k) and Hessian (n, k, k) at coded points ``z`` (n, k), per coded unit."""
    z = np.atleast_2d(np.asarray(z, dtype=float))
    n, k = z.shape
    powers = np.array([(0,) * k] + [tuple(t) for t in model.terms], dtype=int)
    g, H = np.zeros((n, k)), np.zeros((n, k, k))
    for p, b in zip(powers, np.asarray(model.coef_coded, dtype=float)):
        for i in np.flatnonzero(p):
            q = p.copy()
            q[i] -= 1
            g[:, i] += b * p[i] * np.prod(z ** q, axis=1)
            for j in np.flatnonzero(q):
                r = q.copy()
                r[j] -= 1
                H[:, i, j] += b * p[i] * q[j] * np.prod(z ** r, axis=1)
    return g, H


def gradient_hessian(model, x_actual) -> tuple[np.ndarray, np.ndarray]:
    """The model's gradient and Hessian at one point, in actual units (per unit of each factor)."""
    z = model.code(np.asarray(x_actual, dtype=float).reshape(1, -1))
    g, H = coded_gradient_hessian(model, z)
    half = np.array([f.half_range for f in model.factors])   # d z / d x = 1 / half-range
    return g[0] / half, H[0] / np.outer(half, half)


def transmitted_variance(model, z, sd_coded) -> np.ndarray:
    """Var(y) transmitted from factor errors of sd ``sd_coded`` (k,) in coded units at coded points
    ``z`` (n, k): sum g_i^2 s_i^2 + 1/2 sum H_ij^2 s_i^2 s_j^2 (the module's formula), shape (n,)."""
    g, H = coded_gradient_hessian(model, z)
    s2 = np.asarray(sd_coded, dtype=float) ** 2
    return g ** 2 @ s2 + 0.5 * np.einsum("nij,i,j->n", H ** 2, s2, s2)


def propagate(model, x_actual, factor_sd: dict[str, float]) -> PropagatedError:
    """The POE of ``model`` at ``x_actual`` (one point, actual units) for factor errors of standard
    deviation ``factor_sd`` (factor -> sd in its units; a factor not named is held exactly)."""
    if getattr(model, "scale", "identity") != "identity":
        raise RsmInputError(f"{model.response} is fitted on the {model.scale} scale (a share): propagation of "
                            "error is for responses fitted on their own scale")
    names = [f.name for f in model.factors]
    unknown = [n for n in factor_sd if n not in names]
    if unknown:
        raise RsmInputError(f"--factor-sd {unknown[0]}: not a factor of the fit ({', '.join(names)})")
    sd = np.array([float(factor_sd.get(n, 0.0)) for n in names])
    g, _ = gradient_hessian(model, x_actual)
    first = g ** 2 * sd ** 2
    half = np.array([f.half_range for f in model.factors])
    z = model.code(np.asarray(x_actual, dtype=float).reshape(1, -1))
    var = float(transmitted_variance(model, z, sd / half)[0])
    shares = {n: float(first[i] / var) if var > 0 else 0.0 for i, n in enumerate(names) if sd[i] > 0}
    return PropagatedError(model.response, float(np.sqrt(var + model.sigma ** 2)), float(np.sqrt(var)),
                           float(model.sigma), shares)
