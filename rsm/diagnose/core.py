"""``diagnose``: find the effect a response-surface model lacks, add it, report error before/after.

Pure computation on arrays and a DataFrame; the CLI reads files and writes reports around it.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np
import pandas as pd
from scipy import stats

from ..errors import RsmInputError
from ..factors import Factor
from ..terms import MODEL_ORDERS, model_matrix, model_terms, term_to_dict
from .attribute import pair_scores
from .candidates import OUTSIDE_KINDS, Candidate, LibraryContext, build_library
from .candidates.covariates import numbers_the_rows
from .detect import detection_family, partial_f_name
from .result import (EffectCoefficient, CorrelatedRecord, Diagnosis, EffectRecord, ErrorSummary, SkippedCandidate)
from .select import (SelectConfig, Structure, cv_rmse, design, in_sample, kfold_splits, select_with_cv,
                     structure_of)

MIN_TEST_DF = 3  # residual df the base model must leave so a candidate can be tested at all


@dataclass(frozen=True)
class DiagnosisProblem:
    """One response's data, coded and checked, with the candidate library built for it."""

    response: str
    y: np.ndarray
    offset: np.ndarray
    x_coded: np.ndarray
    X0: np.ndarray
    base_label: str
    factor_names: tuple[str, ...]
    candidates: list = field(repr=False)
    order: np.ndarray | None
    extra: dict = field(repr=False)
    model_mode: bool
    run_labels: np.ndarray | None = None   # the runs' numbers in reports (None: 1..n, the row order)

    def subset(self, keep: np.ndarray) -> "DiagnosisProblem":
        """The same problem on the runs where ``keep`` is True (candidates' columns sliced alike)."""
        cands = [c if c.columns is None else replace(c, columns=c.columns[keep]) for c in self.candidates]
        return replace(self, y=self.y[keep], offset=self.offset[keep], x_coded=self.x_coded[keep], X0=self.X0[keep],
                       candidates=cands, order=None if self.order is None else self.order[keep],
                       extra={k: v[keep] for k, v in self.extra.items()},
                       run_labels=None if self.run_labels is None else self.run_labels[keep])


@dataclass(frozen=True, eq=False)
class Corrected:
    """The base and final structures with their full-data fits, for predicting new runs."""

    problem: DiagnosisProblem
    base: Structure
    final: Structure

    def predict(self, which: str, new: "DiagnosisProblem") -> np.ndarray:
        """Predict the runs of ``new`` (a DiagnosisProblem built the same way on other data), in response units."""
        st = self.base if which == "base" else self.final
        X = design(self.problem.X0, self.problem.candidates, st)
        z = self.problem.y - self.problem.offset if st.lam is None else _fwd(self.problem.y, st.lam)
        beta = np.linalg.lstsq(X, z, rcond=None)[0] if X.shape[1] else np.empty(0)
        keys = {c.key: c for c in new.candidates}
        Xn = np.hstack([new.X0] + [keys[self.problem.candidates[i].key].columns for i in st.indices])
        eta = Xn @ beta if Xn.shape[1] else np.zeros(len(new.y))
        if st.lam is None:
            return new.offset + eta
        from .candidates.transforms import inverse
        return inverse(eta, st.lam)


def _fwd(y, lam):
    from .candidates.transforms import forward
    return forward(y, lam)


def build_diagnosis_problem(data: pd.DataFrame, factors: list[Factor], response: str, *, base: str = "quadratic",
                  model=None, order_column: str | None = None, exclude=(), covariates=(),
                  outputs=()) -> DiagnosisProblem:
    """Check the data and build the base model matrix and the candidate library for ``response``.

    ``model`` is a FittedModel (model mode: the discrepancy from its predictions is explained).
    ``covariates`` are columns to test as covariates even if they only number the rows or the runs
    computed them. ``outputs``: columns the runs computed (``rsm.runs.design.computed_columns``),
    skipped as candidates with a note (a post-run outcome is not a covariate).
    ``factors``: Factors or column names (coded over the data's min and max), as in ``fit_models``."""
    from ..fit.data import as_factors
    factors = as_factors(data, factors)
    names = [f.name for f in factors]
    for col in names + [response] + ([order_column] if order_column else []) + list(exclude) + list(covariates):
        if col not in data.columns:
            raise RsmInputError(f"column {col!r} is not in the data (columns: {', '.join(map(str, data.columns))})")
    if response in names:
        raise RsmInputError(f"response {response!r} is also listed as a factor")
    for col in covariates:
        if col in names or col == response or col == order_column or col in exclude:
            raise RsmInputError(f"--covariate {col!r} is also a factor, the response, the order column or excluded")
        if not pd.api.types.is_numeric_dtype(data[col]):
            raise RsmInputError(f"--covariate {col!r} must be a numeric column")
    if base not in MODEL_ORDERS:
        raise RsmInputError(f"--base must be one of {', '.join(MODEL_ORDERS)}")
    y = _numeric(data[response], f"response {response}")
    if not np.all(np.isfinite(y)):
        bad = int(np.sum(~np.isfinite(y)))
        raise RsmInputError(f"response {response} has {bad} missing or non-finite value(s); remove or fill those runs")
    x = np.column_stack([_numeric(data[n], f"factor {n}") for n in names])
    if not np.all(np.isfinite(x)):
        raise RsmInputError("a factor column has missing or non-finite values")
    x_coded = np.column_stack([f.code(x[:, j]) for j, f in enumerate(factors)])
    order = None
    if order_column:
        raw = pd.to_numeric(data[order_column], errors="coerce")
        if raw.isna().any():
            raise RsmInputError(f"order column {order_column!r} must be numeric (run numbers); "
                                f"found {data[order_column][raw.isna()].iloc[0]!r}")
        order = raw.to_numpy(dtype=float)
    n = len(y)
    if model is None:
        terms = tuple(model_terms(len(names), base))
        X0 = model_matrix(x_coded, list(terms))
        offset = np.zeros(n)
        base_label = f"{base} model refitted to the data ({len(terms) + 1} coefficients)"
        if n - X0.shape[1] < MIN_TEST_DF:
            raise RsmInputError(f"{n} runs are too few: the {base} base model has {X0.shape[1]} coefficients "
                                f"and testing candidates needs at least {MIN_TEST_DF} residual degrees of freedom")
    else:
        if list(model.factor_names) != names:
            raise RsmInputError(f"the fit file's factors ({', '.join(model.factor_names)}) differ from --factors")
        terms = ()
        offset = np.asarray(model.predict(x), dtype=float)
        X0 = np.empty((n, 0))
        base_label = "external model (its predictions are the offset; nothing refitted)"
        if n < MIN_TEST_DF + 1:
            raise RsmInputError(f"{n} runs are too few to test any correction of the model")
    skip = set(names) | {response} | set(exclude) | ({order_column} if order_column else set())
    extra = {}
    for col in data.columns:
        if col in skip:
            continue
        s = data[col]
        extra[col] = s.to_numpy(dtype=float) if pd.api.types.is_numeric_dtype(s) else s.to_numpy(dtype=object)
    ctx = LibraryContext(tuple(names), x_coded, terms, model is not None, extra, order_column, order,
                         bool(np.all(y > 0)), tuple(covariates), tuple(outputs))
    return DiagnosisProblem(response, y, offset, x_coded, X0, base_label, tuple(names), build_library(ctx), order, extra,
                   model is not None)


def _numeric(s: pd.Series, what: str) -> np.ndarray:
    v = pd.to_numeric(s, errors="coerce")
    bad = v.isna() & s.notna()
    if bad.any():
        raise RsmInputError(f"{what} must be numeric; found {s[bad].iloc[0]!r}")
    return v.to_numpy(dtype=float)


class DiagnoseResult(NamedTuple):
    """What :func:`run` returns: the ``diagnosis`` (its findings, JSON form and tables) and the
    ``corrected`` structures that predict new runs. Unpacks as ``diagnosis, corrected``."""

    diagnosis: Diagnosis
    corrected: Corrected

    def to_dict(self) -> dict:
        return self.diagnosis.to_dict()

    def to_frame(self, table: str = "effects"):
        return self.diagnosis.to_frame(table)


def run(problem: DiagnosisProblem, cfg: SelectConfig = SelectConfig(), *, with_tests: bool = True,
        column_tests: bool = True, outlier_tests: bool = True) -> DiagnoseResult:
    """Detection, attribution and cross-validated addition: a :class:`DiagnoseResult`.

    ``with_tests`` runs the detection family; within it ``column_tests`` (partial F of candidates
    outside the factor space) and ``outlier_tests`` (externally studentised residuals; outlying runs
    are left out of the search) can be switched off to compare with the omnibus-only gate."""
    p, outliers, outlier_note, outlier_group = problem, (), "", ()
    tests = []
    if with_tests:
        gate = dict(alpha=cfg.alpha, column_tests=column_tests, outlier_tests=outlier_tests and not p.model_mode)
        tests, outliers, keep, m = detection_family(p.y, p.X0, p.x_coded, p.order, p.candidates, p.offset, run_labels=p.run_labels, **gate)
        explained, label, outlier_group = _explained_outliers(p, outliers, keep, m, cfg)
        if outlier_group:
            outlier_note = (f"run(s) {', '.join(str(o.run) for o in outliers)} reject the outlier test, but {label} "
                            "explains them as well as a bad run would and does not stand without them: left out, "
                            "and reported as ambiguous with them")
        if explained:
            outlier_note = (f"run(s) {', '.join(str(o.run) for o in outliers if o.row in explained)} reject the "
                            f"outlier test but are explained by {label}: kept")
            tests, outliers, keep, m = detection_family(p.y, p.X0, p.x_coded, p.order, p.candidates, p.offset,
                                                        run_labels=p.run_labels, not_outlying=explained, **gate)
        if gate["outlier_tests"]:
            hidden = _hidden_outliers(problem, keep, m, cfg, tests)
            if hidden:
                outliers = outliers + hidden
                keep = keep.copy()
                keep[[o.row for o in hidden]] = False
                outlier_note = (outlier_note + "; " if outlier_note else "") + (
                    f"run(s) {', '.join(str(o.run) for o in hidden)} stand out once {hidden[0].note} is in the "
                    "model (Bonferroni over the family): also left out")
        if outliers:
            p = problem.subset(keep)
    cands = p.candidates
    detected = any(t.p_adjusted < cfg.alpha for t in tests if t.name != "outlier")
    allow_tr = not p.model_mode
    # a bad run that cannot be told from an effect concentrated on it: report both, add nothing
    out = select_with_cv(p.y, p.offset, p.X0, cands, replace(cfg, max_effects=0) if outlier_group else cfg, allow_tr)
    base = Structure((), None)
    final = structure_of(out.accepted, cands)
    err_before = _errors(p, base, out.cv_by_size[0])
    err_after = err_before if not out.accepted else _errors(p, final, out.cv_by_size[len(out.accepted)])
    before_all = None
    if outliers:  # the base model as the user had it, on every run, for reference
        full_splits = kfold_splits(len(problem.y), cfg.cv_folds, cfg.cv_repeats, cfg.seed)
        before_all = _errors(problem, base, cv_rmse(problem.y, problem.offset, problem.X0, None, full_splits))
    fit_b = _predict(p, base, problem)           # every run, the left-out ones predicted by the fit without them
    fit_a = fit_b if not out.accepted else _predict(p, final, problem)
    effects = tuple(_record(p, cands, s.index, s, out.frequency.get(s.index), final, cfg) for s in out.accepted)
    effects = tuple(replace(e, correlated=e.correlated + _row_number_pairings(p, cands, out.accepted, k, cfg))
                    for k, e in enumerate(effects))
    rejected = tuple(_record(p, cands, s.index, s, out.frequency.get(s.index), None, cfg, note=why)
                     for s, why in out.rejected)
    ambiguous = ()
    sc = out.path.first_scores
    if out.path.ambiguous:
        ambiguous = (tuple(_record(p, cands, i, None, None, None, cfg, note=out.path.ambiguous_note)
                           for i in out.path.ambiguous),)
    if outlier_group:
        runs = ", ".join(str(o.run) for o in outliers)
        ambiguous += (tuple(_record(p, cands, i, None, None, None, cfg,
                                    note=f"or outlying run(s) {runs}: this effect explains them as well as a bad run "
                                         "would, and does not stand without them") for i in outlier_group),)
    scores, skipped = [], []
    if sc is not None:
        for i, c in enumerate(cands):
            if sc.reason[i] is None:
                scores.append(EffectRecord(**_identity(p, c), statistic=float(sc.statistic[i]), p=float(sc.p[i]),
                                           p_adjusted=float(sc.p_adjusted[i]), vif=float(sc.vif[i])))
            else:
                skipped.append(SkippedCandidate(c.kind, c.label, sc.reason[i]))
    conclusion = _conclusion(detected, effects, ambiguous, rejected, tests, cfg, outliers)
    if outlier_note:
        conclusion = conclusion[:-1] + f"; {outlier_note}."
    diag = Diagnosis(p.response, "model" if p.model_mode else "refit", p.base_label, len(problem.y), tuple(tests),
                     detected, effects, ambiguous, rejected, tuple(scores), tuple(skipped), err_before, err_after,
                     conclusion, cfg.cv_folds, cfg.cv_repeats, cfg.alpha,
                     tuple(problem.y - fit_b), tuple(problem.y - fit_a), tuple(fit_b), tuple(fit_a), outliers, before_all)
    return DiagnoseResult(diag, Corrected(p, base, final))


def _first_candidate(p: DiagnosisProblem, cfg: SelectConfig):
    """The candidate the selection would add first on ``p`` (or the first of the group it stops on),
    the first step's scores, and the candidate indices of that effect (the group, if it stopped on one)."""
    from .attribute import CandidatePack
    from .select import select_path
    path = select_path(p.y, p.offset, p.X0, CandidatePack.build(p.candidates), replace(cfg, max_effects=1),
                       not p.model_mode)
    group = (path.steps[0].index,) if path.steps else tuple(path.ambiguous)
    return (p.candidates[group[0]] if group else None), path.first_scores, group


def _studentised_with(p: DiagnosisProblem, c: Candidate):
    from .candidates.transforms import forward
    from .detect import studentised_residuals
    if c.kind == "transform":
        return studentised_residuals(forward(p.y, c.lam), p.X0)
    return studentised_residuals(p.y, np.hstack([p.X0, c.columns]), p.offset)


def _hidden_outliers(problem: DiagnosisProblem, keep: np.ndarray, family_size: int, cfg: SelectConfig,
                     tests=()):
    """A real effect's lack of fit inflates the base model's residual sd and can hide a bad run from
    the outlier tests. So, once, with the effect found in the model, the kept runs' externally
    studentised residuals are tested again (Bonferroni over the detection family); runs that now
    reject are left out too. The effect is the candidate the selection would add first on the runs
    kept, unless a bad run can have misled the selection: when it would add nothing, or a
    candidate outside the factor space whose own test in the detection family does not reject
    while another's does, the effect is the family's finding (``tests``: the candidate outside the
    factor space whose partial F rejects after Holm). Nothing happens unless some candidate is
    significant after Holm, so under the null this second look rarely runs."""
    from .result import OutlierRecord
    sub = problem.subset(keep) if not keep.all() else problem
    c, _, _ = _first_candidate(sub, cfg)
    found = _rejected_outside_candidate(sub, tests, cfg)
    if found is not None and (c is None or (c.kind in OUTSIDE_KINDS and not _rejects(c, tests, cfg))):
        c = found
    if c is None:
        return ()
    stud = _studentised_with(sub, c)
    if stud is None:
        return ()
    rows = np.flatnonzero(keep)
    t, pv, _ = stud
    hit = [j for j in np.argsort(np.nan_to_num(pv, nan=1.0)) if np.isfinite(pv[j]) and pv[j] * family_size < cfg.alpha]
    labels = np.arange(1, len(keep) + 1) if problem.run_labels is None else problem.run_labels
    return tuple(OutlierRecord(int(labels[rows[j]]), float(t[j]), float(min(1.0, pv[j] * family_size)), int(rows[j]),
                               note=f"{c.kind} {c.label}") for j in hit)


def _family_p(c: Candidate, tests) -> float:
    """``c``'s Holm-adjusted p value in the detection family (1 when the family has no test of it)."""
    return next((t.p_adjusted for t in tests if t.name == partial_f_name(c.key)), 1.0)


def _rejects(c: Candidate, tests, cfg: SelectConfig) -> bool:
    """Whether ``c``'s partial F test rejects after Holm in the detection family."""
    return _family_p(c, tests) < cfg.alpha


def _rejected_outside_candidate(p: DiagnosisProblem, tests, cfg: SelectConfig):
    """The candidate outside the factor space whose partial F test rejects in the detection family
    with the smallest adjusted p (None if none does)."""
    hits = [(_family_p(c, tests), i) for i, c in enumerate(p.candidates) if _rejects(c, tests, cfg)]
    return p.candidates[min(hits)[1]] if hits else None


def _explained_outliers(p: DiagnosisProblem, outliers, keep: np.ndarray, family_size: int, cfg: SelectConfig):
    """Which outlying runs an effect explains. Take the candidate E the selection would add first on
    all runs (or the first of the group it stops on). If with E in the model none of the flagged
    runs is outlying any more (Bonferroni over the family), then either they are E's symptoms or E
    is a term that merely absorbs bad runs. They are E's symptoms, and are kept, when E stands
    without relying on one of them: it explains two or more flagged runs at once, or it is still
    significant on the runs kept without them (one confirmatory test of the one effect already
    chosen, at level alpha). Otherwise the data cannot tell a bad run
    from E concentrated on it: the runs stay out, E (with its alias group) is reported as ambiguous
    with them, and nothing is added. When E leaves some flagged run outlying, all stay out.

    Returns (rows to keep, E's label, candidate indices of the ambiguous group or ())."""
    if not outliers:
        return (), "", ()
    c, _, group = _first_candidate(p, cfg)
    stud = None if c is None else _studentised_with(p, c)
    if stud is None:
        return (), "", ()
    pv = stud[1]
    rows = tuple(o.row for o in outliers if np.isfinite(pv[o.row]) and pv[o.row] * family_size >= cfg.alpha)
    if len(rows) < len(outliers):
        return (), "", ()
    if len(rows) < 2:
        _, sc, _ = _first_candidate(p.subset(keep), cfg)
        i = group[0]
        if sc is None or not np.nan_to_num(sc.p[i], nan=1.0) < cfg.alpha:
            return (), f"{c.kind} {c.label}", group
    return rows, f"{c.kind} {c.label}", ()


def _predict(fitted_on: DiagnosisProblem, st: Structure, at: DiagnosisProblem) -> np.ndarray:
    """Predictions at the runs of ``at`` of structure ``st`` fitted to ``fitted_on``."""
    return Corrected(fitted_on, st, st).predict("final", at)


def _errors(p: DiagnosisProblem, st: Structure, cv: float):
    """In-sample RMSE and PRESS of ``st`` on ``p``, with its cross-validated RMSE ``cv``."""
    X = design(p.X0, p.candidates, st)
    fitted, press, *_ = in_sample(p.y, p.offset, X, st.lam)
    rmse = float(np.sqrt(np.mean((p.y - fitted) ** 2)))
    return ErrorSummary(rmse, cv, press)


def _identity(p: DiagnosisProblem, c: Candidate) -> dict:
    return {"kind": c.kind, "label": c.label, "key": c.key,
            "term": term_to_dict(c.term, list(p.factor_names)) if c.term is not None else None,
            "column": c.column, "transform": c.transform}


ROW_NUMBER_NOTE = ("not a candidate: it only numbers the rows; if the rows are in run order, give it as "
                   "--order-column to test a drift against this effect")


def _row_number_pairings(p, cands, accepted, k, cfg) -> tuple[CorrelatedRecord, ...]:
    """The columns skipped because they only number the rows, compared with the ``k``-th added
    effect as correlated candidates are (canonical correlation at least ``corr_min`` after the
    model it was added to, both conditional p values), but reported only: the user has not said that
    the row order is the run order, so such a column does not compete. On a blocked experiment run
    block by block the row number and the block go together, and the record says so."""
    c = cands[accepted[k].index]
    if c.columns is None:
        return ()
    st = structure_of(accepted[:k], cands)
    X = design(p.X0, cands, st)
    z = p.y - p.offset if st.lam is None else _fwd(p.y, st.lam)
    out = []
    for d in cands:
        if d.kind != "covariate" or d.columns is not None or d.column not in p.extra:
            continue
        v = p.extra[d.column]
        if not (np.asarray(v).dtype.kind in "biuf" and numbers_the_rows(v)):
            continue
        row = replace(d, columns=np.asarray(v, dtype=float)[:, None], column_names=(d.column,), skip_reason=None)
        got = pair_scores(z, X, c, row, cfg.corr_min)
        if got is not None:
            out.append(CorrelatedRecord(d.kind, d.label, d.column, *got, note=ROW_NUMBER_NOTE))
    return tuple(out)


def _record(p, cands, i, step, freq, final: Structure | None, cfg, note=""):
    c = cands[i]
    coefs = ()
    if final is not None and c.kind != "transform":
        X = design(p.X0, cands, final)
        z = p.y - p.offset if final.lam is None else _fwd(p.y, final.lam)
        _, resid, dfr, xtx_inv = in_sample(p.y, p.offset, X, final.lam)[2:]
        beta = np.linalg.lstsq(X, z, rcond=None)[0]
        s2 = float(resid @ resid) / dfr if dfr > 0 else np.nan
        start = p.X0.shape[1] + sum(cands[j].k for j in final.indices[: final.indices.index(i)])
        t = stats.t.ppf(1 - cfg.alpha / 2, dfr) if dfr > 0 else np.nan
        rows = []
        for j, name in enumerate(c.column_names):
            b = float(beta[start + j])
            se = float(np.sqrt(s2 * xtx_inv[start + j, start + j]))
            rows.append(EffectCoefficient(name, b, se, b - t * se, b + t * se))
        coefs = tuple(rows)
    kw = _identity(p, c)
    if step is not None:
        kw.update(statistic=step.statistic, p=step.p, p_adjusted=step.p_adjusted, vif=step.vif,
                  correlated=tuple(CorrelatedRecord(cands[q.other].kind, cands[q.other].label, cands[q.other].column,
                                                    q.correlation, q.p_this_given_other, q.p_other_given_this)
                                   for q in step.correlated))
    return EffectRecord(**kw, selection_frequency=float(freq) if freq is not None else float("nan"),
                        coefficients=coefs, note=note)


def _conclusion(detected, effects, ambiguous, rejected, tests, cfg, outliers=()) -> str:
    rej = [t.name for t in tests if t.p_adjusted < cfg.alpha and t.name != "outlier"]
    head = (f"detection tests reject after Holm ({', '.join(rej)})" if detected
            else "no detection test rejects after Holm")
    in_family = [o for o in outliers if not o.note]   # the second look's runs are named in its own note
    if in_family:
        head += ("; outlying run(s) " + ", ".join(str(o.run) for o in in_family)
                 + " (externally studentised residual, same Holm family) left out of the search")
    if effects:
        return head + "; added " + ", ".join(f"{e.kind} {e.label}" for e in effects) + "."
    if ambiguous:
        labels = " / ".join(e.label for e in ambiguous[0])
        return head + f"; the best candidate cannot be told apart on this design ({labels}): reported as ambiguous, none added."
    if rejected:
        return head + "; " + ", ".join(e.label for e in rejected) + " was significant on the full data but failed the cross-validation checks: none added."
    if detected:
        return head + "; no candidate in the library explains it: none added."
    return head + "; no missing effect was detected."
