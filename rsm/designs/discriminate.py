"""Runs that tell apart candidate terms the existing design cannot (a T-optimal augmentation).

Setting: a base model X0 fitted to existing runs, and candidate columns z_1..z_m (one term each)
that fit those runs equally well (an alias group). If candidate i is the truth, with coefficient
beta_i, the F test of z_i added to the model (X0, z_j) of a rival j has non-centrality

    lambda_ij = beta_i^2 * z_i' (I - P[X0, z_j]) z_i / sigma^2

over the runs of the design: the T-criterion of Atkinson & Fedorov (1975) for the two models, on the
difference of their columns given the base (what of the truth the rival cannot fit). On an aliased
design lambda_ij is (near) zero for every pair. The new runs are chosen to maximise the smallest
lambda_ij over ordered pairs (i true, j rival), each at the size beta_i and noise sigma estimated
from the existing data with candidate i in the model: "the planted size seen in the data".

Why T and not D_s: D_s (the determinant of the candidates' information given the base) makes all
candidates estimable together in one model, which is not the question asked and needs at least as
many new runs as candidates minus one before it is even defined; T maximises the very quantity that
decides whether the test between two candidates separates them, at the effect size the data show,
and is defined for any number of new runs. Its weakness is the usual one of local designs: it
relies on the estimated size, which here only scales each pair's lambda.

Columns of the base model that are not polynomial terms (a block's intercepts, a run-order drift,
what ``rsm diagnose`` added before it stopped on the group) come as ``extra_old`` at the existing
runs and ``extra_new`` at the new runs (by position: the new runs as a block of their own, or their
place in the run order): they are nuisance columns of X0 like the base terms, fixed, not chosen.

The search is an exchange over a candidate grid (coordinate exchange: each new run in turn moved to
the grid point that raises the criterion most, until no move helps), from seeded random starts.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import RsmInputError
from ..terms import Term, model_matrix


@dataclass(frozen=True, eq=False)
class PairSeparation:
    true_index: int
    rival_index: int
    lambda_before: float    # non-centrality on the existing runs alone
    lambda_after: float     # with the new runs
    power_after: float      # power of the 1-df F test at level alpha, with the new runs
    df_resid_after: int


@dataclass(frozen=True, eq=False)
class DiscriminationDesign:
    new_coded: np.ndarray               # (K, k)
    sizes: np.ndarray                   # beta_i estimated on the existing runs (coded units)
    sigma: np.ndarray                   # residual sd of the model with candidate i, existing runs
    pairs: tuple[PairSeparation, ...]
    criterion_before: float             # min over pairs of lambda_ij
    criterion_after: float
    correlation_before: np.ndarray      # canonical correlations of the residualised candidate columns
    correlation_after: np.ndarray
    starts: int


def _residualised(X0: np.ndarray, Z: np.ndarray) -> np.ndarray:
    Q, _ = np.linalg.qr(X0)
    return Z - Q @ (Q.T @ Z)


def non_centralities(X0: np.ndarray, Z: np.ndarray, sizes: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """lambda[i, j] (i true, j rival) over the rows of X0 and Z; the diagonal is NaN."""
    m = Z.shape[1]
    lam = np.full((m, m), np.nan)
    R = _residualised(X0, Z)  # candidates after the base model
    for j in range(m):
        rj = R[:, j]
        nj = float(rj @ rj)
        for i in range(m):
            if i == j:
                continue
            ri = R[:, i]
            left = float(ri @ ri) - (float(ri @ rj) ** 2 / nj if nj > 1e-300 else 0.0)
            lam[i, j] = sizes[i] ** 2 * max(left, 0.0) / sigma[i] ** 2
    return lam


def canonical_correlations(X0: np.ndarray, Z: np.ndarray) -> np.ndarray:
    """|corr| between each pair of candidate columns after removing the base (what diagnose's alias check uses)."""
    R = _residualised(X0, Z)
    norms = np.linalg.norm(R, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        U = R / np.where(norms > 0, norms, np.nan)
    return np.abs(U.T @ U)


def f_test_power(lam: float, df_num: int, df_den: int, alpha: float) -> float:
    """Power of the F test at level ``alpha`` when its non-centrality is ``lam``: alpha at lam = 0 (the
    central F), rising to 1. scipy's ncf.sf gives 1 - alpha - 1 = -0.95 at a non-centrality of exactly 0
    (scipy 1.17), which rsm augment printed as "power -0.95"; so lam <= 0 is the central F, and the
    result is kept in [alpha, 1], where the power of a level-alpha F test lies."""
    from scipy import stats

    if not lam > 0:
        return float(alpha)
    crit = stats.f.isf(alpha, df_num, df_den)
    return float(min(max(stats.ncf.sf(crit, df_num, df_den, lam), alpha), 1.0))


def _criterion(lam: np.ndarray) -> float:
    off = lam[~np.isnan(lam)]
    return float(off.min() + 1e-6 * off.mean())  # the mean breaks ties between equal minima


def _without_empty_columns(X: np.ndarray) -> np.ndarray:
    """X without its all-zero columns (a new block's indicator at the existing runs), which would
    hand the QR basis an arbitrary direction."""
    return X[:, np.any(X != 0, axis=0)]


def candidate_sizes(x_coded: np.ndarray, y: np.ndarray, base_terms: list[Term], cand_terms: list[Term],
                    extra: np.ndarray | None = None):
    """(beta_i, sigma_i) of each candidate fitted with the base model (and its ``extra`` columns)
    on the existing runs."""
    X0 = model_matrix(x_coded, base_terms)
    if extra is not None:
        X0 = _without_empty_columns(np.hstack([X0, extra]))
    sizes, sigmas = [], []
    for t in cand_terms:
        X = np.hstack([X0, model_matrix(x_coded, [t], with_intercept=False)])
        beta, *_ = np.linalg.lstsq(X, y, rcond=None)
        resid = y - X @ beta
        df = len(y) - np.linalg.matrix_rank(X)
        if df < 1:
            raise RsmInputError("the existing runs leave no residual degrees of freedom to estimate the noise")
        sizes.append(float(beta[-1]))
        sigmas.append(float(np.sqrt(resid @ resid / df)))
    return np.array(sizes), np.array(sigmas)


def discriminating_runs(x_coded: np.ndarray, y: np.ndarray, base_terms: list[Term], cand_terms: list[Term],
                        n_new: int, grid: np.ndarray, starts: int = 5, seed: int = 0, alpha: float = 0.05,
                        sizes: np.ndarray | None = None, sigma: np.ndarray | None = None,
                        extra_old: np.ndarray | None = None, extra_new: np.ndarray | None = None
                        ) -> DiscriminationDesign:
    """``n_new`` runs from ``grid`` (coded) maximising min lambda_ij over the candidates ``cand_terms``;
    ``extra_old`` (n_old, e) and ``extra_new`` (n_new, e): further base columns, given."""
    if n_new < 1:
        raise RsmInputError("--runs must be at least 1")
    if len(cand_terms) < 2:
        raise RsmInputError("an ambiguous group needs at least two candidate terms to tell apart")
    if len(set(map(tuple, cand_terms))) < len(cand_terms):   # same columns at every run, any run
        raise RsmInputError("the candidate terms repeat a term: identical candidates cannot be told apart by any run")
    if len(grid) == 0:
        raise RsmInputError("no candidate point lies inside the bounds and constraints")
    if (extra_old is None) != (extra_new is None):
        raise ValueError("extra_old and extra_new go together")
    if extra_old is not None and (extra_old.shape[0] != len(x_coded) or extra_new.shape != (n_new, extra_old.shape[1])):
        raise ValueError("extra_old must have a row per existing run and extra_new one per new run, same columns")
    if sizes is None or sigma is None:
        sizes, sigma = candidate_sizes(x_coded, y, base_terms, cand_terms, extra_old)
    if np.any(sigma <= 0):
        raise RsmInputError("the existing runs fit exactly (no noise left): the separation is undefined")
    G0 = model_matrix(grid, base_terms)
    GZ = model_matrix(grid, cand_terms, with_intercept=False)
    X0_old = model_matrix(x_coded, base_terms)
    Z_old = model_matrix(x_coded, cand_terms, with_intercept=False)
    if extra_old is not None:
        X0_old = np.hstack([X0_old, extra_old])
    E_new = np.zeros((n_new, 0)) if extra_new is None else np.asarray(extra_new, float)

    def score(idx):
        X0 = np.vstack([X0_old, np.hstack([G0[idx], E_new])])
        Z = np.vstack([Z_old, GZ[idx]])
        return _criterion(non_centralities(X0, Z, sizes, sigma))

    rng = np.random.default_rng(seed)
    best_idx, best = None, -np.inf
    for _ in range(starts):
        idx = rng.integers(0, len(grid), n_new)
        current = score(idx)
        improved = True
        while improved:
            improved = False
            for pos in range(n_new):
                keep = idx[pos]
                values = np.empty(len(grid))
                for g in range(len(grid)):
                    idx[pos] = g
                    values[g] = score(idx)
                g = int(np.argmax(values))
                if values[g] > current * (1 + 1e-12) + 1e-15:
                    idx[pos], current, improved = g, float(values[g]), True
                else:
                    idx[pos] = keep
        if current > best:
            best, best_idx = current, idx.copy()
    new = grid[best_idx]
    X0_before = _without_empty_columns(X0_old)
    lam_before = non_centralities(X0_before, Z_old, sizes, sigma)
    X0_all = np.vstack([X0_old, np.hstack([G0[best_idx], E_new])])
    Z_all = np.vstack([Z_old, GZ[best_idx]])
    lam_after = non_centralities(X0_all, Z_all, sizes, sigma)
    df2 = len(X0_all) - np.linalg.matrix_rank(X0_all) - 2
    pairs = []
    m = len(cand_terms)
    for i in range(m):
        for j in range(m):
            if i == j:
                continue
            power = f_test_power(lam_after[i, j], 1, df2, alpha) if df2 >= 1 else float("nan")
            pairs.append(PairSeparation(i, j, float(lam_before[i, j]), float(lam_after[i, j]), power, int(df2)))
    off = ~np.isnan(lam_after)
    return DiscriminationDesign(new, sizes, sigma, tuple(pairs), float(np.nanmin(lam_before)),
                                float(lam_after[off].min()), canonical_correlations(X0_before, Z_old),
                                canonical_correlations(X0_all, Z_all), starts)
