"""Polynomial model terms and model matrices.

A term is a tuple of non-negative integer powers, one per factor, in factor order: with
factors (A, B, C), ``(1, 1, 0)`` is AB and ``(2, 0, 0)`` is A². The intercept is all zeros.
In JSON a term is a mapping from factor name to power, e.g. ``{"angle_deg": 2}``.
"""
from __future__ import annotations

from itertools import combinations

import numpy as np

Term = tuple[int, ...]

MODEL_ORDERS = ("linear", "2fi", "quadratic", "cubic")


def intercept(n_factors: int) -> Term:
    return (0,) * n_factors


def _unit(n: int, i: int, power: int = 1) -> Term:
    t = [0] * n
    t[i] = power
    return tuple(t)


def model_terms(n_factors: int, order: str) -> list[Term]:
    """The terms of a standard polynomial model, intercept excluded, in Design-Expert's order:
    main effects, two-factor interactions, squares, then (cubic) three-factor interactions,
    A²B-type terms and cubes."""
    if order not in MODEL_ORDERS:
        raise ValueError(f"model order must be one of {', '.join(MODEL_ORDERS)}")
    n = n_factors
    terms = [_unit(n, i) for i in range(n)]
    if order == "linear":
        return terms
    terms += [tuple(1 if k in (i, j) else 0 for k in range(n)) for i, j in combinations(range(n), 2)]
    if order == "2fi":
        return terms
    terms += [_unit(n, i, 2) for i in range(n)]
    if order == "quadratic":
        return terms
    terms += [tuple(1 if k in c else 0 for k in range(n)) for c in combinations(range(n), 3)]
    for i in range(n):
        for j in range(n):
            if i != j:
                t = [0] * n
                t[i], t[j] = 2, 1
                terms.append(tuple(t))
    terms += [_unit(n, i, 3) for i in range(n)]
    return terms


def term_label(term: Term, names: list[str]) -> str:
    """``angle_deg:pull_mm_s``, ``angle_deg^2``; ``intercept`` for the constant."""
    parts = []
    for name, p in zip(names, term):
        if p == 1:
            parts.append(name)
        elif p > 1:
            parts.append(f"{name}^{p}")
    return ":".join(parts) if parts else "intercept"


def term_to_dict(term: Term, names: list[str]) -> dict[str, int]:
    return {name: int(p) for name, p in zip(names, term) if p}


def term_from_dict(mapping: dict[str, int], names: list[str]) -> Term:
    unknown = set(mapping) - set(names)
    if unknown:
        raise ValueError(f"term names unknown factor(s): {', '.join(sorted(unknown))}")
    return tuple(int(mapping.get(name, 0)) for name in names)


def model_matrix(x: np.ndarray, terms: list[Term], with_intercept: bool = True) -> np.ndarray:
    """Columns x1^p1 * x2^p2 * ... for each term; x is (n_runs, n_factors)."""
    x = np.atleast_2d(np.asarray(x, dtype=float))
    cols = [np.ones(x.shape[0])] if with_intercept else []
    for term in terms:
        col = np.ones(x.shape[0])
        for j, p in enumerate(term):
            if p:
                col = col * x[:, j] ** p
        cols.append(col)
    return np.column_stack(cols) if cols else np.empty((x.shape[0], 0))


def aliased_columns(X: np.ndarray, labels: list[str]) -> tuple[int, list[str]]:
    """Which columns of a model matrix the runs cannot tell apart: (how many combinations of
    columns vanish on every run, the labels of the columns in them), (0, []) when X has full
    column rank. The columns are scaled to unit length first, so the answer does not depend on
    the factors' units; the rank tolerance is numpy's (matrix_rank)."""
    X = np.asarray(X, dtype=float)
    norms = np.linalg.norm(X, axis=0)
    if np.any(norms == 0):  # a column that is zero on every run is aliased with nothing but itself
        zero = [lab for lab, nrm in zip(labels, norms) if nrm == 0]
        rest = X[:, norms > 0]
        missing, others = aliased_columns(rest, [lab for lab, nrm in zip(labels, norms) if nrm > 0])
        return missing + len(zero), zero + others
    scaled = X / norms
    s, vt = np.linalg.svd(scaled, full_matrices=True)[1:]
    tol = s.max(initial=0.0) * max(X.shape) * np.finfo(float).eps
    rank = int(np.sum(s > tol))
    null = vt[rank:]
    if not len(null):
        return 0, []
    weight = np.max(np.abs(null), axis=0)
    return len(null), [lab for lab, w in zip(labels, weight) if w > 1e-8]


def divides(small: Term, big: Term) -> bool:
    """True when ``small`` is contained in ``big`` (every power at most as large)."""
    return all(s <= b for s, b in zip(small, big)) and small != big


def is_hierarchical(terms: list[Term]) -> bool:
    """Every lower-order term contained in a term of the model is in the model too."""
    present = set(terms) | {intercept(len(terms[0]))} if terms else set()
    for t in terms:
        for parent in _parents(t):
            if parent not in present:
                return False
    return True


def _parents(term: Term) -> list[Term]:
    """The terms one power below ``term`` (the ones hierarchy requires)."""
    out = []
    for j, p in enumerate(term):
        if p:
            t = list(term)
            t[j] -= 1
            out.append(tuple(t))
    return out


def required_by(term: Term, terms: list[Term]) -> bool:
    """True when another term of the model contains ``term`` (so hierarchy keeps it)."""
    return any(divides(term, other) for other in terms if other != term)
