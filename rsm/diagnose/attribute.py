"""Attribution: score every estimable candidate against the current model, Holm-adjust across them,
and check aliasing (VIF against the current columns; canonical correlation between candidates).

Column candidates get a partial F test of current + candidate against current. Transforms get a
Box-Cox profile likelihood ratio against no transform (lambda 1), referred to chi-square(1): for a
fixed lambda this statistic is at most the one at the maximum-likelihood lambda, so the p value is
conservative.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import special

from .candidates import Candidate
from .candidates.transforms import normalised
from .linalg import RANK_TOL, orthonormal_basis, residualise, spans_constant

MIN_RESID_DF = 2  # residual degrees of freedom a candidate must leave for its F test to mean anything


def holm(p: np.ndarray) -> np.ndarray:
    """Holm step-down adjusted p values (NaN entries are left out and stay NaN): the numbers of
    statsmodels' ``multipletests(p, method="holm")`` (tests/test_diagnose_library.py checks them
    equal), computed here because statsmodels 0.15's Holm branch calls ``gc.collect()`` on every
    call: 77 ms a call in a process holding the diagnosis, against 0.05 ms, and a diagnosis makes
    about 26 calls (each step of the selection in every cross-validation fold)."""
    p = np.asarray(p, dtype=float)
    out = np.full_like(p, np.nan)
    ok = np.flatnonzero(np.isfinite(p))
    m = ok.size
    if m == 0:
        return out
    order = ok[np.argsort(p[ok], kind="stable")]
    adj = np.maximum.accumulate((m - np.arange(m)) * p[order])
    out[order] = np.minimum(adj, 1.0)
    return out


@dataclass(frozen=True)
class StepScores:
    """Scores of all candidates at one step (arrays indexed like the candidate list)."""

    statistic: np.ndarray
    p: np.ndarray
    p_adjusted: np.ndarray
    vif: np.ndarray
    reason: tuple            # None when scored, else why it was not
    single_basis: np.ndarray = field(repr=False)   # unit residualised columns of the one-column candidates
    single_pos: dict = field(repr=False, default_factory=dict)   # candidate index -> column of single_basis
    multi_bases: dict = field(repr=False, default_factory=dict)  # candidate index -> orthonormal basis
    residual: np.ndarray | None = field(repr=False, default=None)  # current model's residual of z
    dfr: int = 0                                                   # its residual degrees of freedom


@dataclass(frozen=True, eq=False)
class CandidatePack:
    """The candidates in array form, so a step (and each cross-validation fold) scores them with a few
    matrix products: one-column candidates stacked into one matrix, the others kept apart."""

    cands: list
    single: np.ndarray            # candidate indices with one column
    Zs: np.ndarray                # (n, len(single))
    multi: tuple                  # ((index, Z), ...)
    transforms: np.ndarray        # candidate indices of transforms
    static_reason: tuple          # skip reason per candidate fixed by the library (None otherwise)

    @classmethod
    def build(cls, cands: list[Candidate]) -> "CandidatePack":
        single, cols, multi, tr = [], [], [], []
        for i, c in enumerate(cands):
            if c.skip_reason:
                continue
            if c.kind == "transform":
                tr.append(i)
            elif c.k == 1:
                single.append(i)
                cols.append(c.columns[:, 0])
            else:
                multi.append((i, c.columns))
        n = next((c.columns.shape[0] for c in cands if c.columns is not None), 0)
        Zs = np.column_stack(cols) if cols else np.empty((n, 0))
        return cls(cands, np.array(single, dtype=int), Zs, tuple(multi), np.array(tr, dtype=int),
                   tuple(c.skip_reason for c in cands))

    def subset(self, rows: np.ndarray) -> "CandidatePack":
        return CandidatePack(self.cands, self.single, self.Zs[rows], tuple((i, Z[rows]) for i, Z in self.multi),
                             self.transforms, self.static_reason)


def score_candidates(z: np.ndarray, X: np.ndarray, pack: CandidatePack, active: np.ndarray,
                     y_positive: np.ndarray | None, transformed: bool, boxcox: np.ndarray | None = None,
                     has_const: bool | None = None) -> StepScores:
    """Score the ``active`` candidates on response ``z`` (already transformed, if a transform was
    added) against model columns ``X``. ``y_positive`` is the raw response for Box-Cox (None when
    transforms do not apply); ``boxcox`` may carry its normalised transforms (the transforms'
    lambdas, then 1) precomputed; ``has_const`` whether X spans the constant, if known."""
    n = len(z)
    Q = orthonormal_basis(X)
    p_cur = Q.shape[1]
    r = residualise(Q, z[:, None])[:, 0]
    rss = float(r @ r)
    dfr = n - p_cur
    if has_const is None:
        has_const = spans_constant(Q)
    m = len(pack.cands)
    stat = np.full(m, np.nan)
    pval = np.full(m, np.nan)
    vif = np.full(m, np.nan)
    reason = list(pack.static_reason)
    for i in range(m):
        if not active[i] and reason[i] is None:
            reason[i] = "already in the model"
    # one-column candidates, all at once
    Ub = np.empty((n, 0))
    pos: dict = {}
    if pack.single.size:
        if dfr - 1 < MIN_RESID_DF:
            for i in pack.single:
                if reason[i] is None:
                    reason[i] = f"too few runs: {n} runs leave {dfr - 1} residual df with this candidate"
        else:
            Z = pack.Zs
            Zr = residualise(Q, Z)
            left = np.einsum("ij,ij->j", Zr, Zr)
            Zc = Z - Z.mean(axis=0) if has_const else Z
            total = np.maximum(np.einsum("ij,ij->j", Zc, Zc), 1e-300)
            share = left / total
            norm = np.sqrt(np.maximum(left, 1e-300))
            Ub = Zr / norm
            proj = Ub.T @ r
            ss = proj**2
            denom = (rss - ss) / (dfr - 1)
            with np.errstate(divide="ignore", invalid="ignore"):
                f = np.where(denom > 0, ss / denom, np.inf)
            pv = special.fdtrc(1, dfr - 1, f)
            for j, i in enumerate(pack.single):
                if reason[i] is not None:
                    continue
                if not share[j] >= RANK_TOL:
                    reason[i] = "not estimable: aliased with the current model's columns on this design"
                    continue
                stat[i], pval[i], vif[i] = f[j], pv[j], 1.0 / share[j]
                pos[int(i)] = j
    multi_bases = {}
    for i, Z in pack.multi:
        if reason[i] is not None:
            continue
        k = Z.shape[1]
        if dfr - k < MIN_RESID_DF:
            reason[i] = f"too few runs: {n} runs leave {dfr - k} residual df with this candidate"
            continue
        Zr = residualise(Q, Z)
        Zc = Z - Z.mean(axis=0) if has_const else Z
        share = np.einsum("ij,ij->j", Zr, Zr) / np.maximum(np.einsum("ij,ij->j", Zc, Zc), 1e-300)
        U = orthonormal_basis(Zr)
        if np.any(share < RANK_TOL) or U.shape[1] < k:
            reason[i] = "not estimable: aliased with the current model's columns on this design"
            continue
        proj = U.T @ r
        ss = float(proj @ proj)
        denom = (rss - ss) / (dfr - k)
        f = (ss / k) / denom if denom > 0 else np.inf
        stat[i], pval[i], vif[i] = f, float(special.fdtrc(k, dfr - k, f)), float(1.0 / share.min())
        multi_bases[int(i)] = U
    lam_idx = [int(i) for i in pack.transforms if reason[i] is None]
    if lam_idx:
        if transformed or y_positive is None:
            for i in lam_idx:
                reason[i] = "a transform is already applied" if transformed else "transforms do not apply here"
        else:
            if boxcox is not None and len(lam_idx) == len(pack.transforms):
                zn = boxcox
            else:
                zn = normalised(y_positive, np.array([pack.cands[i].lam for i in lam_idx] + [1.0]))
            rn = residualise(Q, zn)
            rss_l = np.einsum("ij,ij->j", rn, rn)
            lr = n * np.log(rss_l[-1] / rss_l[:-1])
            for j, i in enumerate(lam_idx):
                stat[i] = lr[j]
                pval[i] = float(special.chdtrc(1, lr[j])) if lr[j] > 0 else 1.0
    # The transform question is one test (the profile maximum over the lambda grid against lambda 1),
    # so it enters the Holm family once; the other lambdas are reported with p_adjusted 1.
    tr = [i for i in lam_idx if np.isfinite(pval[i])]
    family = pval.copy()
    best_tr = min(tr, key=lambda i: (pval[i], -stat[i])) if tr else None
    for i in tr:
        if i != best_tr:
            family[i] = np.nan
    adj = holm(family)
    for i in tr:
        if i != best_tr:
            adj[i] = 1.0
    return StepScores(stat, pval, adj, vif, tuple(reason), Ub, pos, multi_bases, r, dfr)


def _basis(scores: StepScores, i: int) -> np.ndarray | None:
    """Orthonormal basis of candidate i's columns after the current model (None if not scored)."""
    if i in scores.single_pos:
        return scores.single_basis[:, [scores.single_pos[i]]]
    return scores.multi_bases.get(i)


def correlated_with(scores: StepScores, top: int, corr_min: float, eligible) -> list[tuple[int, float]]:
    """(candidate, canonical correlation) for every scored candidate in ``eligible`` whose columns,
    after removing the current model, have largest canonical correlation with ``top``'s of at least
    ``corr_min``."""
    U = _basis(scores, top)
    if U is None:
        return []
    out = []
    if scores.single_pos:
        idx = np.array(list(scores.single_pos.keys()))
        cols = np.array([scores.single_pos[i] for i in idx])
        s = np.linalg.norm(U.T @ scores.single_basis[:, cols], axis=0)  # canonical corr with one column
        out += [(int(i), float(min(v, 1.0))) for i, v in zip(idx, s) if i != top and v >= corr_min and eligible[i]]
    for j, V in scores.multi_bases.items():
        if j != top and eligible[j]:
            v = float(np.linalg.svd(U.T @ V, compute_uv=False)[0])
            if v >= corr_min:
                out.append((int(j), min(v, 1.0)))
    return sorted(out, key=lambda t: (-t[1], t[0]))


def pair_scores(z: np.ndarray, X: np.ndarray, a, b, corr_min: float) -> tuple[float, float, float] | None:
    """(canonical correlation, p of ``a`` given ``b``, p of ``b`` given ``a``) of two candidates'
    columns after the model ``X``, as the selection compares correlated candidates; None when their
    correlation is below ``corr_min`` or either cannot be scored."""
    both = np.ones(2, dtype=bool)
    sc = score_candidates(z, X, CandidatePack.build([a, b]), both, None, False)
    pairs = correlated_with(sc, 0, corr_min, both)
    if not pairs:
        return None
    return pairs[0][1], conditional_p(sc, 0, 1), conditional_p(sc, 1, 0)


def conditional_p(scores: StepScores, a: int, b: int) -> float:
    """p value of the partial F test of candidate ``a`` added to the current model plus candidate
    ``b``; 1 when ``a`` has nothing left once ``b`` is in (aliased), NaN when too few runs."""
    Ua, Ub, r = _basis(scores, a), _basis(scores, b), scores.residual
    if Ua is None or Ub is None or r is None:
        return float("nan")
    rb = r - Ub @ (Ub.T @ r)
    # a's columns after b (Ua is already orthogonal to the model); a direction keeping less than
    # RANK_TOL of its (unit) length is aliased with b, as in the scoring's estimability check
    Wu, sv, _ = np.linalg.svd(Ua - Ub @ (Ub.T @ Ua), full_matrices=False)
    W = Wu[:, sv**2 >= RANK_TOL]
    k = W.shape[1]
    if k == 0:
        return 1.0
    df2 = scores.dfr - Ub.shape[1] - k
    if df2 < 1:
        return float("nan")
    proj = W.T @ rb
    ss = float(proj @ proj)
    denom = (float(rb @ rb) - ss) / df2
    f = (ss / k) / denom if denom > 0 else np.inf
    return float(special.fdtrc(k, df2, f))

