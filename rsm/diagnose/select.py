"""Addition: add the best surviving candidate, refit, repeat; then guard against selection bias by
repeating the whole selection inside repeated K-fold cross-validation.

An effect found on the full data is accepted only if it is significant after Holm adjustment, it
lowers the cross-validated error of the model it joins, and the same selection run on the training
part of each fold picks it in more than ``min_frequency`` of the folds. Effects after the first
rejected one are not accepted (they were chosen conditional on it).

A fold picks an effect when its own selection finds a candidate significant after Holm at that
step (the effect's detection must survive leaving runs out) and attributes the step to it: its
best candidate, after the comparison with correlated candidates below, even when that comparison
cannot tell the two apart on the fold (``select_path``'s ``poll``). The frequency measures whether
the folds agree on which effect it is; a fold that stops on an ambiguous group would otherwise
count as disagreeing only because its fewer runs leave the conditional tests without power (on an
18-run Box-Behnken design a fold keeps 5 residual df beside the quadratic and a block).

Correlated candidates: before the best candidate is added, every candidate whose columns (after
the current model) have canonical correlation at least ``corr_min`` with it is tested against it
both ways (partial F of each given the other, at level alpha). If one is significant given the
other and the other not, the first dominates: it is added (switching to it if it was not the
best by p value) and the other is recorded as correlated with it. If both are, the one with the
smaller p value given the other is added (it explains more beyond the other; for candidates of
equal df that is also the better one alone) and the other recorded (it may still be added
later). Only if neither is significant given the other is the pair ambiguous: the selection
stops and reports the group, none added. A switch goes only to a candidate significant after
Holm at this step.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .attribute import CandidatePack, StepScores, conditional_p, correlated_with, score_candidates
from .candidates import Candidate
from .candidates.transforms import forward, inverse, normalised
from .linalg import hat_diagonal, lstsq_fit


@dataclass(frozen=True)
class SelectConfig:
    """Settings of the selection and its cross-validation."""

    alpha: float = 0.05
    max_effects: int = 2
    corr_min: float = 0.5           # canonical correlation from which two candidates are tested against each other
    vif_max: float = 1000.0         # above this a candidate is too close to the current model to attribute
    cv_folds: int = 10             # 10-fold keeps 90% of the runs for each fold's selection (small designs)
    cv_repeats: int = 2
    min_frequency: float = 0.5      # an effect must be selected in more than this share of folds
    seed: int = 0


@dataclass(frozen=True)
class Pairing:
    """A candidate correlated with an added one: canonical correlation and both conditional p values."""

    other: int
    correlation: float
    p_this_given_other: float
    p_other_given_this: float


@dataclass(frozen=True)
class Step:
    index: int
    statistic: float
    p: float
    p_adjusted: float
    vif: float
    correlated: tuple[Pairing, ...] = ()


@dataclass(frozen=True)
class SelectionPath:
    steps: tuple[Step, ...]
    ambiguous: tuple[int, ...] = ()       # candidate indices the design cannot tell apart (selection stopped)
    ambiguous_note: str = ""
    first_scores: StepScores | None = field(default=None, repr=False)


@dataclass(frozen=True)
class Structure:
    """A model: the base columns, added candidate columns, and an optional transform."""

    indices: tuple[int, ...]
    lam: float | None


def structure_of(steps, cands: list[Candidate]) -> Structure:
    idx = tuple(s.index if isinstance(s, Step) else s for s in steps)
    lam = None
    for i in idx:
        if cands[i].kind == "transform":
            lam = cands[i].lam
    return Structure(tuple(i for i in idx if cands[i].kind != "transform"), lam)


def design(X0: np.ndarray, cands: list[Candidate], st: Structure) -> np.ndarray:
    """The model matrix of structure ``st``: the base columns, then each added candidate's."""
    return np.hstack([X0] + [cands[i].columns for i in st.indices])


def select_path(y: np.ndarray, offset: np.ndarray, X0: np.ndarray, pack: CandidatePack,
                cfg: SelectConfig, allow_transforms: bool, poll: bool = False) -> SelectionPath:
    """The forward selection on one data set (the full data or one fold's training part).

    ``poll``: a cross-validation fold's selection, asked which candidate each step adds. A step
    still needs a candidate significant after Holm on the fold (that re-test is what keeps the
    null addition rate below the family's level), but when the best one cannot be told apart from
    a correlated candidate the step names the one the comparison ends on instead of stopping: on a
    fold's fewer residual df, chance canonical correlations above ``corr_min`` are common and the
    conditional tests lack power, which says nothing about which effect the fold would attribute
    the step to (``select_with_cv``)."""
    cands = pack.cands
    multi = dict(pack.multi)
    single = {int(i): j for j, i in enumerate(pack.single)}
    z = y - offset
    X = X0
    active = np.ones(len(cands), dtype=bool)
    transformed = False
    steps: list[Step] = []
    first = None
    ypos = y if allow_transforms and np.all(y > 0) else None
    boxcox = None
    if ypos is not None and pack.transforms.size:
        boxcox = normalised(ypos, np.array([cands[i].lam for i in pack.transforms] + [1.0]))
    # refit mode: the base has the intercept; model mode: unknown until a candidate adds it (recheck)
    has_const = True if X0.shape[1] and np.allclose(X0[:, 0], 1.0) else None
    for step in range(max(cfg.max_effects, 1)):  # max_effects 0: score only (the report lists the scores)
        sc = score_candidates(z, X, pack, active, ypos, transformed, boxcox, has_const)
        if first is None:
            first = sc
        if step >= cfg.max_effects:
            break
        ok = np.flatnonzero(np.nan_to_num(sc.p_adjusted, nan=2.0) < cfg.alpha)
        if ok.size == 0:
            break
        tr = [i for i in ok if cands[i].kind == "transform"]
        pool = tr if tr else list(ok)  # transforms before terms: unequal variance mimics interactions
        top = min(pool, key=lambda i: (sc.p[i], -sc.statistic[i]))
        pairs: tuple = ()
        if cands[top].kind != "transform":
            eligible = active & np.isfinite(sc.p) & np.array([c.kind != "transform" for c in cands])
            top, pairs, group = resolve_correlated(sc, top, set(int(i) for i in ok), eligible, cfg)
            if group and not poll:
                return SelectionPath(tuple(steps), (top,) + group,
                                     "indistinguishable on this design: neither is significant given the other",
                                     first)
            if sc.vif[top] > cfg.vif_max:
                return SelectionPath(tuple(steps), (top,),
                                     f"VIF {sc.vif[top]:.3g} against the current model's columns", first)
        steps.append(Step(int(top), float(sc.statistic[top]), float(sc.p[top]), float(sc.p_adjusted[top]),
                          float(sc.vif[top]), pairs))
        active[top] = False
        if cands[top].kind == "transform":
            z = forward(y, cands[top].lam)
            transformed = True
        else:
            X = np.hstack([X, multi[top] if top in multi else pack.Zs[:, [single[top]]]])
    return SelectionPath(tuple(steps), (), "", first)


def resolve_correlated(sc: StepScores, top: int, significant: set, eligible: np.ndarray, cfg: SelectConfig):
    """Test ``top`` against each candidate correlated with it (see the module docstring). Returns
    (the candidate to add, its Pairings, the candidates it cannot be told apart from)."""
    seen = {top}
    while True:
        pairs, group, better = [], [], []
        for j, rho in correlated_with(sc, top, cfg.corr_min, eligible):
            p_top = conditional_p(sc, top, j)
            p_j = conditional_p(sc, j, top)
            top_sig, j_sig = p_top < cfg.alpha, p_j < cfg.alpha   # NaN (too few runs) is not significant
            pairs.append(Pairing(j, rho, p_top, p_j))
            if j_sig and not (p_top <= p_j):
                better.append((p_j, j, top_sig))    # more evidence given top than top has given it
            elif not j_sig and not top_sig:
                group.append(j)
        nxt = next((j for _, j, _ in sorted(better) if j in significant and j not in seen), None)
        if nxt is None:
            # a candidate that dominates top but may not be added itself (not significant after Holm):
            # if top is not significant given it either way, the two cannot be told apart
            group += [j for _, j, top_sig in better if not top_sig]
            return top, tuple(pairs), tuple(group)
        seen.add(nxt)
        top = nxt


def kfold_splits(n: int, folds: int, repeats: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Repeated K-fold splits (train, test), deterministic in ``seed``."""
    rng = np.random.default_rng(seed)
    k = max(2, min(folds, n))
    out = []
    for _ in range(repeats):
        perm = rng.permutation(n)
        for part in np.array_split(perm, k):
            test = np.sort(part)
            train = np.setdiff1d(np.arange(n), test, assume_unique=True)
            out.append((train, test))
    return out


def cv_error(y, offset, X, lam, splits, error) -> float:
    """The one cross-validation loop: for each (train, test) split, fit X to the training runs'
    response (``y - offset``, or ``forward(y, lam)`` with a transform) and take
    ``error(test, eta)``, the test runs' errors given their linear predictor ``eta`` on the fitted
    scale; returns the root mean square of every split's errors."""
    sq, count = 0.0, 0
    for train, test in splits:
        z = y[train] - offset[train] if lam is None else forward(y[train], lam)
        beta, *_ = lstsq_fit(X[train], z)
        eta = X[test] @ beta if X.shape[1] else np.zeros(len(test))
        e = error(test, eta)
        sq += float(e @ e)
        count += len(test)
    return float(np.sqrt(sq / count))


def cv_rmse(y, offset, X, lam, splits) -> float:
    """Cross-validated RMSE in the response's units (predictions transformed back)."""
    def in_response_units(test, eta):
        return y[test] - (offset[test] + eta if lam is None else inverse(eta, lam))
    with np.errstate(over="ignore", invalid="ignore"):
        return cv_error(y, offset, X, lam, splits, in_response_units)


def _boxcox_unit(y, lam) -> float:
    """What divides a Box-Cox residual to put it on the normalised scale (geometric mean of y)."""
    gm = float(np.exp(np.mean(np.log(y))))
    scale = gm if lam == 0 else abs(lam) * gm ** (lam - 1.0)
    return scale if lam else 1.0 / scale


def cv_normalised_rmse(y, offset, X, lam, splits) -> float:
    """Cross-validated RMSE on the Box-Cox scale normalised by the geometric mean of y (the scale
    on which the profile likelihood compares lambdas), so models with different transforms are
    compared fairly; equal to the RMSE in response units when there is no transform. Raw-scale
    squared error would favour the untransformed fit under multiplicative noise by construction."""
    if lam is None:
        return cv_rmse(y, offset, X, lam, splits)
    unit = _boxcox_unit(y, lam)
    return cv_error(y, offset, X, lam, splits, lambda test, eta: (forward(y[test], lam) - eta) / unit)


def in_sample(y, offset, X, lam):
    """Fitted values and PRESS (leave-one-out through the hat matrix), in the response's units."""
    z = y - offset if lam is None else forward(y, lam)
    beta, resid, dfr, xtx_inv = lstsq_fit(X, z)
    h = hat_diagonal(X)
    with np.errstate(divide="ignore", invalid="ignore"):
        loo = np.where(h < 1 - 1e-10, resid / (1 - h), np.nan)
    if lam is None:
        fitted = y - resid
        loo_pred = y - loo
    else:
        fitted = inverse(z - resid, lam)
        loo_pred = inverse(z - loo, lam)
    with np.errstate(over="ignore", invalid="ignore"):
        press = float(np.sum((y - loo_pred) ** 2))
    return fitted, press, beta, resid, dfr, xtx_inv


@dataclass(frozen=True)
class SelectionOutcome:
    path: SelectionPath
    accepted: tuple[Step, ...]
    rejected: tuple[tuple[Step, str], ...]
    frequency: dict                 # candidate index -> share of folds that selected it
    cv_by_size: tuple[float, ...]   # cross-validated RMSE of base, base + 1st, ... (full-data path)


def select_with_cv(y, offset, X0, cands, cfg: SelectConfig, allow_transforms: bool) -> SelectionOutcome:
    pack = CandidatePack.build(cands)
    path = select_path(y, offset, X0, pack, cfg, allow_transforms)
    splits = kfold_splits(len(y), cfg.cv_folds, cfg.cv_repeats, cfg.seed)
    counts: dict[int, int] = {}
    if path.steps:
        # each fold's selection gets as many steps as the full-data one took, and is polled (see above)
        fold_cfg = replace(cfg, max_effects=len(path.steps))
        for train, _ in splits:
            fp = select_path(y[train], offset[train], X0[train], pack.subset(train), fold_cfg, allow_transforms,
                             poll=True)
            for s in fp.steps:
                counts[s.index] = counts.get(s.index, 0) + 1
    freq = {i: counts.get(i, 0) / len(splits) for i in set(counts) | {s.index for s in path.steps}}
    cvs, sts = [], []
    for j in range(len(path.steps) + 1):
        st = structure_of(path.steps[:j], cands)
        sts.append(st)
        cvs.append(cv_rmse(y, offset, design(X0, cands, st), st.lam, splits))
    accepted, rejected = [], []
    for j, s in enumerate(path.steps):
        why = []
        if freq[s.index] <= cfg.min_frequency:
            why.append(f"selected in {freq[s.index]:.0%} of {len(splits)} folds")
        lam = sts[j + 1].lam
        if lam is not None:  # compare on the scale where transforms are comparable
            after = cv_normalised_rmse(y, offset, design(X0, cands, sts[j + 1]), lam, splits)
            before = cv_normalised_rmse(y, offset, design(X0, cands, sts[j]), sts[j].lam, splits) \
                if sts[j].lam == lam else _cv_on_scale(y, offset, design(X0, cands, sts[j]), lam, splits)
            what = "cross-validated RMSE on the normalised Box-Cox scale"
        else:
            after, before, what = cvs[j + 1], cvs[j], "cross-validated RMSE"
        if not after < before:
            why.append(f"{what} {after:.4g} not below {before:.4g}")
        if rejected or why:
            rejected.append((s, "; ".join(why) if why else "follows a rejected effect"))
        else:
            accepted.append(s)
    return SelectionOutcome(path, tuple(accepted), tuple(rejected), freq, tuple(cvs))


def _cv_on_scale(y, offset, X, lam, splits) -> float:
    """CV error of an untransformed fit measured on the normalised Box-Cox scale of ``lam``
    (its predictions are transformed, clipped to the positive range the transform needs)."""
    unit = _boxcox_unit(y, lam)
    floor = 1e-3 * float(np.min(y))

    def on_the_scale(test, eta):
        pred = np.maximum(offset[test] + eta, floor)
        return (forward(y[test], lam) - forward(pred, lam)) / unit
    return cv_error(y, offset, X, None, splits, on_the_scale)
