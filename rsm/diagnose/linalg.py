"""Least-squares kernels shared by detection, attribution and selection (plain arrays in, arrays out).

Everything is written in terms of an orthonormal basis ``Q`` of the current model's columns so a
candidate's partial F test costs one projection: residualise the candidate's columns against ``Q``
and project the current residual onto what is left.
"""
from __future__ import annotations

import numpy as np

RANK_TOL = 1e-8  # share of a column's centred norm left after projection below which it is aliased


def orthonormal_basis(X: np.ndarray) -> np.ndarray:
    """An orthonormal basis (n, rank) of the column space of X (reduced QR with a rank check)."""
    if X.shape[1] == 0:
        return np.empty((X.shape[0], 0))
    Q, R = np.linalg.qr(X)
    d = np.abs(np.diag(R))
    keep = d > RANK_TOL * max(d.max(), 1.0)
    if keep.all():
        return Q
    U, s, _ = np.linalg.svd(X, full_matrices=False)
    return U[:, s > RANK_TOL * s.max()]


def spans_constant(Q: np.ndarray) -> bool:
    """True when the columns of the orthonormal basis ``Q`` span the constant column (an intercept)."""
    if Q.shape[1] == 0:
        return False
    one = np.ones(Q.shape[0]) / np.sqrt(Q.shape[0])
    left = one - Q @ (Q.T @ one)
    return float(left @ left) < 1e-10


def residualise(Q: np.ndarray, Z: np.ndarray) -> np.ndarray:
    """Z minus its projection on span(Q)."""
    if Q.shape[1] == 0:
        return Z.copy()
    return Z - Q @ (Q.T @ Z)


def lstsq_fit(X: np.ndarray, y: np.ndarray):
    """OLS coefficients, residuals, residual df and the (X'X)^-1 matrix (for standard errors).

    A rank-deficient X (a cross-validation fold that left out the runs a term needs) gets the
    minimum-norm solution and a pseudo-inverse, not the huge coefficients a triangular solve with
    a near-zero pivot would give."""
    n, p = X.shape
    if p == 0:
        return np.empty(0), y.copy(), n, np.empty((0, 0))
    Q, R = np.linalg.qr(X)
    d = np.abs(np.diag(R))
    if not np.all(d > RANK_TOL * max(d.max(), 1.0)):
        beta, _, rank, _ = np.linalg.lstsq(X, y, rcond=None)
        return beta, y - X @ beta, n - int(rank), np.linalg.pinv(X.T @ X)
    beta = np.linalg.solve(R, Q.T @ y)
    resid = y - X @ beta
    Rinv = np.linalg.solve(R, np.eye(p))
    return beta, resid, n - p, Rinv @ Rinv.T


def hat_diagonal(X: np.ndarray) -> np.ndarray:
    if X.shape[1] == 0:
        return np.zeros(X.shape[0])
    Q = orthonormal_basis(X)
    return np.einsum("ij,ij->i", Q, Q)


CANCELLATION = 1e-6  # a left-out RSS below this share of the total is refitted: the subtraction lost its digits


def rss_without_each_run(B: np.ndarray, r: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Residual sum of squares of the fit on the columns ``B`` with each run left out in turn, given
    the residual ``r`` and leverages ``h`` of the fit on all runs (NaN where h_i is 1).

    RSS minus r_i^2 / (1 - h_i); where one run carries nearly all of the RSS (a typo a million times
    the noise) that subtraction cancels, and those runs are refitted without the run (the residual
    of ``r`` on the other rows is that of the response, ``B``'s fitted part lying in their span)."""
    ok = h < 1 - 1e-10
    total = float(r @ r)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(ok, total - r**2 / (1 - h), np.nan)
    for i in np.flatnonzero(ok & ~(out > CANCELLATION * total)):
        rows = np.arange(len(r)) != i
        left = residualise(orthonormal_basis(B[rows]), r[rows][:, None])[:, 0]
        out[i] = float(left @ left)
    return out
