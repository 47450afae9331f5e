"""Canonical analysis of a second-order surface and the path of steepest ascent or descent, on
plain arrays in coded units (factors on [-1, +1]).

A model with terms up to second order is written  y = b0 + b'x + x'Bx  with B symmetric
(B_ii the square's coefficient, B_ij half the interaction's). The stationary point solves
grad y = b + 2Bx = 0, x_s = -B^-1 b / 2, with predicted value b0 + b'x_s / 2. The eigenvalues of B
give the nature: all negative a maximum, all positive a minimum, mixed signs a saddle. An
eigenvalue with |lambda| <= RIDGE_TOL * max|lambda| counts as zero: the surface is a ridge along
its eigenvector, and x_s is taken in the span of the other eigenvectors (the point of the ridge
nearest the design centre; R rsm's ``canonical`` does the same with its threshold).

The path of steepest ascent of a first-order model is the straight line along b. With second-order
terms it is the ridge-analysis path (Hoerl 1959; Draper 1963): on each sphere |x| = r the point where
y is largest, x(mu) = -(B - mu I)^-1 b / 2 with mu above the largest eigenvalue (below the smallest
for descent), mu found for each radius by root finding.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..terms import Term

RIDGE_TOL = 0.01  # |eigenvalue| at most this share of the largest |eigenvalue| counts as zero (a ridge)


@dataclass(frozen=True, eq=False)
class Canonical:
    """Canonical analysis in coded units; ``stationary_actual`` in the factors' units."""

    stationary_coded: np.ndarray
    stationary_actual: np.ndarray
    predicted: float
    eigenvalues: np.ndarray      # descending
    eigenvectors: np.ndarray     # columns, matching eigenvalues
    nature: str                  # maximum, minimum, saddle or ridge
    inside_region: bool          # every coded coordinate within [-1, +1] (the factor ranges)
    distance_coded: float        # |x_s| from the design centre
    ridge_tol: float = RIDGE_TOL


def second_order_parts(terms: list[Term], coef: np.ndarray) -> tuple[float, np.ndarray, np.ndarray] | None:
    """(b0, b, B) of a model whose terms are all of degree <= 2 (``coef`` has the intercept first);
    None when a term is of higher order."""
    k = len(terms[0]) if terms else 0
    b = np.zeros(k)
    B = np.zeros((k, k))
    for term, c in zip(terms, coef[1:]):
        powers = [(j, p) for j, p in enumerate(term) if p]
        degree = sum(p for _, p in powers)
        if degree == 1:
            b[powers[0][0]] = c
        elif degree == 2 and len(powers) == 1:
            B[powers[0][0], powers[0][0]] = c
        elif degree == 2:
            (i, _), (j, _) = powers
            B[i, j] = B[j, i] = c / 2.0
        else:
            return None
    return float(coef[0]), b, B


def predict_second_order(b0: float, b: np.ndarray, B: np.ndarray, x: np.ndarray) -> np.ndarray:
    x = np.atleast_2d(x)
    return b0 + x @ b + np.einsum("ij,jk,ik->i", x, B, x)


def canonical_analysis(terms: list[Term], coef: np.ndarray, factors) -> Canonical | None:
    """The canonical analysis, or None when the model has no second-order term or a higher-order one."""
    parts = second_order_parts(list(terms), np.asarray(coef, dtype=float))
    if parts is None:
        return None
    b0, b, B = parts
    if not np.any(B):
        return None
    values, vectors = np.linalg.eigh(B)
    order = np.argsort(values)[::-1]
    values, vectors = values[order], vectors[:, order]
    for j in range(vectors.shape[1]):  # a fixed sign (largest component positive) so runs compare
        if vectors[np.argmax(np.abs(vectors[:, j])), j] < 0:
            vectors[:, j] = -vectors[:, j]
    big = float(np.max(np.abs(values)))
    active = np.abs(values) > RIDGE_TOL * big
    U = vectors[:, active]
    xs = -0.5 * U @ ((U.T @ b) / values[active])
    if not active.all():
        nature = "ridge"
    elif np.all(values < 0):
        nature = "maximum"
    elif np.all(values > 0):
        nature = "minimum"
    else:
        nature = "saddle"
    actual = np.array([f.decode(xs[j]) for j, f in enumerate(factors)], dtype=float)
    predicted = float(predict_second_order(b0, b, B, xs)[0])
    return Canonical(xs, actual, predicted, values, vectors, nature, bool(np.all(np.abs(xs) <= 1.0 + 1e-12)),
                     float(np.linalg.norm(xs)))


@dataclass(frozen=True, eq=False)
class PathPoint:
    distance_coded: float
    coded: np.ndarray
    actual: np.ndarray
    predicted: float


def steepest_path(terms: list[Term], coef: np.ndarray, factors, direction: str = "ascent", steps: int = 10,
                  step_coded: float = 0.5) -> list[PathPoint]:
    """Points at coded distances 0, step, ..., steps * step along the path of steepest ``direction``
    (ascent or descent): a straight line for a first-order model, the ridge-analysis path otherwise."""
    from scipy.optimize import brentq

    parts = second_order_parts(list(terms), np.asarray(coef, dtype=float))
    if parts is None:
        raise ValueError("the path of steepest ascent needs a model of order at most two")
    b0, b, B = parts
    sign = 1.0 if direction == "ascent" else -1.0
    if not np.any(b) and not np.any(B):
        raise ValueError("the model is flat (no factor term): there is no direction of steepest ascent")
    radii = step_coded * np.arange(steps + 1)
    points = []
    if not np.any(B):
        d = sign * b / np.linalg.norm(b)
        xs = [r * d for r in radii]
    else:
        # ascent of y is descent of -y: work with sign * (b, B), for which mu must exceed its largest eigenvalue
        bs, Bs = sign * b, sign * B
        lam_max = float(np.max(np.linalg.eigvalsh(Bs)))
        eye = np.eye(len(b))

        def x_of(mu):
            return -0.5 * np.linalg.solve(Bs - mu * eye, bs)

        xs = []
        for r in radii:
            if r == 0:
                xs.append(np.zeros(len(b)))
                continue
            if not np.any(bs):  # b = 0: the path leaves the centre along the leading eigenvector
                vals, vecs = np.linalg.eigh(Bs)
                xs.append(r * vecs[:, -1])
                continue
            lo = lam_max + 1e-12 * max(1.0, abs(lam_max))
            # |x(mu)| falls from +inf (mu at the largest eigenvalue, when b has a component there) to 0
            hi = lam_max + 1.0
            while np.linalg.norm(x_of(hi)) > r:
                hi = lam_max + 2.0 * (hi - lam_max)
            if np.linalg.norm(x_of(lo)) < r:  # b orthogonal to the top eigenvector (the "hard case")
                vals, vecs = np.linalg.eigh(Bs)
                x0 = x_of(lam_max + 1e-9)
                top = vecs[:, -1]
                xs.append(x0 + np.sqrt(max(r**2 - x0 @ x0, 0.0)) * top)
                continue
            mu = brentq(lambda m: np.linalg.norm(x_of(m)) - r, lo, hi, xtol=1e-14, rtol=1e-14, maxiter=500)
            xs.append(x_of(mu))
    for r, x in zip(radii, xs):
        actual = np.array([f.decode(x[j]) for j, f in enumerate(factors)], dtype=float)
        points.append(PathPoint(float(r), np.asarray(x, dtype=float), actual,
                                float(predict_second_order(b0, b, B, x)[0])))
    return points
