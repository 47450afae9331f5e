"""Detection: omnibus tests on the base model's residuals, Holm-adjusted across the tests.

- lack of fit against pure error (only with replicated design points),
- RESET (squares and cubes of the fitted values added to the model; F test),
- Breusch-Pagan, Koenker's studentised form (squared residuals on the factors; n R^2 ~ chi-square),
- run-order autocorrelation, Breusch-Godfrey of order 1 (residuals on the model and the previous
  run's residual, in run order; F form, R^2/(1-R^2) (n-p-1) ~ F(1, n-p-1)); Durbin-Watson noted.

``detection_family`` adds, in ONE Holm family with those (the adjustment of statsmodels'
``multipletests``, method "holm"):

- a partial F test of each candidate outside the factor space (covariates, blocks, run-order
  drift: every column candidate that is not a polynomial term) added to the base model, so an
  effect that the design's replicates absorb into pure error is still seen; its p value is the
  weighted Bonferroni combination of the test on all runs and with each run left out in turn, so
  one bad run masks it less (``candidate_tests``);
- one test per run of the base model's externally studentised residual (two-sided, t with
  n - p - 1 df), so an outlying run is a finding of its own.

Runs whose outlier test rejects in the family are left out; the effect tests (omnibus and
partial F) are then recomputed on the runs kept and the family adjusted again with the outlier
tests' p values unchanged (the same hypotheses, the same family size). Under the global null no
run is left out unless the family has already made an error, so the false-alarm rate of the
family stays at most alpha.
"""
from __future__ import annotations

import numpy as np
from scipy import stats
from statsmodels.stats.diagnostic import het_breuschpagan
from statsmodels.stats.stattools import durbin_watson

from ..fit.lack_of_fit import lack_of_fit
from .attribute import holm
from .candidates import OUTSIDE_KINDS
from .linalg import orthonormal_basis, residualise, rss_without_each_run, spans_constant
from .result import OutlierRecord, TestResult

MIN_OUTLIER_DF = 3  # residual df the base model must leave for studentised residuals to be tested
PLAIN_SHARE = 0.8  # share of a candidate's level for its test on all runs; the rest to its run-deleted tests


def partial_f_name(key: str) -> str:
    """The detection family's name for the partial F test of the candidate ``key``."""
    return f"partial_f[{key}]"


def _f_test(r: np.ndarray, Q: np.ndarray, Z: np.ndarray, n: int):
    rss0 = float(r @ r)
    U = orthonormal_basis(residualise(Q, Z))
    k = U.shape[1]
    df2 = n - Q.shape[1] - k
    if k == 0 or df2 < 1:
        return None
    ss = float(np.sum((U.T @ r) ** 2))
    f = (ss / k) / ((rss0 - ss) / df2) if rss0 > ss else np.inf
    return f, k, df2, float(stats.f.sf(f, k, df2))


def lack_of_fit_test(r: np.ndarray, x_coded: np.ndarray, p_model: int) -> TestResult | None:
    """The lack-of-fit test (``rsm.fit.lack_of_fit``) on the residuals ``r`` of a ``p_model``-column model."""
    lof = lack_of_fit(x_coded, r, float(r @ r), p_model, decimals=9)
    if lof is None:
        return None
    return TestResult("lack_of_fit", float(lof.f), f"{lof.df_lof},{lof.df_pe}", lof.p,
                      note="pure error is zero" if lof.ss_pe <= 0 else "")


def omnibus_tests(z: np.ndarray, X: np.ndarray, x_coded: np.ndarray, order: np.ndarray | None,
                  offset: np.ndarray | None = None, adjust: bool = True) -> list[TestResult]:
    """All applicable tests on the residuals of ``z`` (minus ``offset``) regressed on ``X``; Holm-adjusted
    among themselves unless ``adjust`` is False (then ``detection_family`` adjusts them)."""
    n = len(z)
    off = np.zeros(n) if offset is None else offset
    Q = orthonormal_basis(X)
    r = residualise(Q, (z - off)[:, None])[:, 0]
    fitted = z - r
    out = []
    lof = lack_of_fit_test(r, x_coded, Q.shape[1])
    if lof is not None:
        out.append(lof)
    s = np.std(fitted)
    if s > 0:
        f0 = (fitted - fitted.mean()) / s
        res = _f_test(r, Q, np.column_stack([f0**2, f0**3]), n)
        if res is not None:
            f, k, df2, p = res
            out.append(TestResult("reset", f, f"{k},{df2}", p, note="fitted values squared and cubed"))
    exog = np.column_stack([np.ones(n), x_coded])
    if np.sum(r**2) > 0:
        lm, p_lm, _, _ = het_breuschpagan(r, exog)
        out.append(TestResult("breusch_pagan", float(lm), str(x_coded.shape[1]), float(p_lm),
                              note="Koenker's studentised form, squared residuals on the factors"))
    if order is not None:
        idx = np.argsort(order, kind="stable")
        e = r[idx]
        lag = np.concatenate([[0.0], e[:-1]])
        Qo = Q[idx]
        Zb = np.column_stack([Qo, lag]) if Qo.shape[1] else lag[:, None]
        Ub = orthonormal_basis(Zb)
        fit = Ub @ (Ub.T @ e)
        r2 = float(fit @ fit) / float(e @ e) if float(e @ e) > 0 else 0.0
        # F form of the LM statistic: n R^2 against chi-square(1) rejected 10.6% of null data sets at
        # 5% on the 36-run bao2024 design (n - p = 26 residual df); the F form is exact for a fixed lag
        df2 = n - Q.shape[1] - 1
        f = r2 / (1 - r2) * df2 if r2 < 1 else np.inf
        out.append(TestResult("run_order_autocorrelation", f, f"1,{df2}", float(stats.f.sf(f, 1, df2)),
                              note=f"Breusch-Godfrey order 1, F form; Durbin-Watson {durbin_watson(e):.3f}"))
    if not adjust:
        return out
    adj = holm(np.array([t.p for t in out])) if out else []
    return [TestResult(t.name, t.statistic, t.df, t.p, float(a), t.note) for t, a in zip(out, adj)]


def run_deleted_f(r: np.ndarray, Q: np.ndarray, U: np.ndarray, dfr: int) -> tuple[np.ndarray, int]:
    """The partial F of the orthonormal columns ``U`` (already orthogonal to the base basis ``Q``)
    with each run left out in turn: (F per run, NaN where leaving it out changes a rank; denominator
    df). ``r`` is the base model's residual and ``dfr`` the residual df with ``U`` in, on all runs.

    Leaving run i out is adding its indicator column, so each RSS drops by r_i^2 / (1 - h_i) of its
    own model (base, or base plus ``U``): two fits give all n tests exactly."""
    r1 = r - U @ (U.T @ r)
    h0 = np.einsum("ij,ij->i", Q, Q)
    h1 = h0 + np.einsum("ij,ij->i", U, U)
    ok = h1 < 1 - 1e-10
    rss0 = np.where(ok, rss_without_each_run(Q, r, h0), np.nan)
    rss1 = rss_without_each_run(np.hstack([Q, U]), r1, h1)
    df2 = dfr - 1
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(rss1 > 0, ((rss0 - rss1) / U.shape[1]) / (rss1 / df2), np.inf)
    return np.where(ok, np.maximum(f, 0.0), np.nan), df2


def candidate_tests(z: np.ndarray, X: np.ndarray, candidates, offset: np.ndarray | None = None,
                    run_labels=None) -> list[TestResult]:
    """Partial F test of each estimable candidate outside the factor space added to the base model.

    One bad run inflates the residual sd and can mask a real effect (on a 22-run CCD a run shifted
    by 5-8 sd left a planted covariate undetected in 1 data set in 6). So each candidate's p value
    is the weighted Bonferroni combination of its test on all runs (a share PLAIN_SHARE of the
    level) and of the n tests with one run left out each (the rest, split evenly): p = min(1,
    p_all / PLAIN_SHARE, n_tests min_i p_i / (1 - PLAIN_SHARE)). Each test is exact under the
    null, so the combined p is valid and the family's Holm step is unchanged. ``run_labels`` name the
    runs in notes (default 1..n)."""
    n = len(z)
    labels = np.arange(1, n + 1) if run_labels is None else np.asarray(run_labels)
    off = np.zeros(n) if offset is None else offset
    Q = orthonormal_basis(X)
    r = residualise(Q, (z - off)[:, None])[:, 0]
    out = []
    for c in candidates:
        if c.kind not in OUTSIDE_KINDS or c.skip_reason is not None or c.columns is None:
            continue
        Z = c.columns - (c.columns.mean(axis=0) if spans_constant(Q) else 0.0)
        norm = np.linalg.norm(Z, axis=0)
        if np.any(norm == 0):
            continue
        res = _f_test(r, Q, Z / norm, n)  # unit columns, so the rank check is on the share left
        if res is None:
            continue
        f, k, df2, p = res
        note = f"{c.kind} {c.label} added to the base model"
        if df2 >= 2:
            f_i, df2_i = run_deleted_f(r, Q, orthonormal_basis(residualise(Q, Z / norm)), df2)
            p_i = stats.f.sf(f_i, k, df2_i)
            if np.isfinite(p_i).any():
                j = int(np.nanargmin(p_i))
                p_left = float(np.isfinite(p_i).sum() * p_i[j] / (1 - PLAIN_SHARE))
                note += "; p also with each run left out (weighted Bonferroni)"
                if p_left < p / PLAIN_SHARE:
                    note += f", smallest without run {labels[j]} (F {float(f_i[j]):.4g} on {k},{df2_i})"
                p = min(1.0, p / PLAIN_SHARE, p_left)
        out.append(TestResult(partial_f_name(c.key), f, f"{k},{df2}", p, note=note))
    return out


def studentised_residuals(z: np.ndarray, X: np.ndarray, offset: np.ndarray | None = None):
    """Externally studentised residuals of the OLS fit of ``z`` on ``X`` and their two-sided p values
    (t with n - p - 1 df); NaN for runs with leverage 1. None when too few residual df."""
    n = len(z)
    off = np.zeros(n) if offset is None else offset
    Q = orthonormal_basis(X)
    dfr = n - Q.shape[1]
    if dfr - 1 < MIN_OUTLIER_DF or Q.shape[1] == 0:
        return None
    r = residualise(Q, (z - off)[:, None])[:, 0]
    h = np.einsum("ij,ij->i", Q, Q)
    ok = h < 1 - 1e-10
    s2 = rss_without_each_run(Q, r, h) / (dfr - 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(ok & (s2 > 0), r / np.sqrt(s2 * (1 - h)), np.nan)
    p = np.where(np.isfinite(t), 2 * stats.t.sf(np.abs(t), dfr - 1), np.nan)
    return t, p, dfr - 1


def detection_family(z, X, x_coded, order, candidates, offset=None, *, alpha=0.05, column_tests=True,
                     outlier_tests=True, run_labels=None, not_outlying=()):
    """The detection gate as one Holm family. Returns (tests, outliers, keep, family_size): the effect
    tests plus one summary row for the outlier tests, the outlying runs (OutlierRecord), the boolean
    mask of the runs kept for the search, and the number of tests in the family. Rows in
    ``not_outlying`` are not left out even if their test rejects (an effect explains them)."""
    n = len(z)
    off = np.zeros(n) if offset is None else offset
    labels = np.arange(1, n + 1) if run_labels is None else np.asarray(run_labels)

    def effect_tests(rows):
        t = omnibus_tests(z[rows], X[rows], x_coded[rows], None if order is None else order[rows], off[rows],
                          adjust=False)
        if column_tests:
            t += candidate_tests(z[rows], X[rows], [_rows(c, rows) for c in candidates], off[rows], labels[rows])
        return t

    everything = np.ones(n, dtype=bool)
    tests = effect_tests(everything)
    stud = studentised_residuals(z, X, off) if outlier_tests else None
    p_out = stud[1] if stud is not None else np.empty(0)
    p_eff = np.array([t.p for t in tests], dtype=float)
    adj = holm(np.concatenate([p_eff, p_out]))
    adj_out = adj[len(tests):]
    flagged = np.array([i for i in np.flatnonzero(np.nan_to_num(adj_out, nan=1.0) < alpha)
                        if i not in set(not_outlying)], dtype=int)
    keep = everything.copy()
    keep[flagged] = False
    if flagged.size:
        tests = effect_tests(keep)
        p_eff = np.array([t.p for t in tests], dtype=float)
    adj_eff = holm(np.concatenate([p_eff, p_out]))[: len(tests)]
    out = [TestResult(t.name, t.statistic, t.df, t.p, float(a), t.note) for t, a in zip(tests, adj_eff)]
    outliers = ()
    if stud is not None and np.isfinite(p_out).any():
        t_s, _, df = stud
        j = int(np.nanargmin(p_out))
        out.append(TestResult("outlier", float(abs(t_s[j])), str(df), float(p_out[j]), float(adj_out[j]),
                              note=f"largest |externally studentised residual| (run {labels[j]}) of "
                                   f"{int(np.isfinite(p_out).sum())} runs, each a test in this family"))
        outliers = tuple(OutlierRecord(int(labels[i]), float(t_s[i]), float(adj_out[i]), int(i))
                         for i in sorted(flagged, key=lambda i: p_out[i]))
    return out, outliers, keep, int(np.isfinite(adj).sum())


def _rows(c, rows):
    from dataclasses import replace
    return c if c.columns is None else replace(c, columns=c.columns[rows])

