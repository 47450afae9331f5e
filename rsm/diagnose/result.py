"""Frozen result records of ``rsm diagnose``, their JSON form (``to_dict`` / ``from_dict``) and
their tables (``Diagnosis.to_frame``)."""
from __future__ import annotations

from dataclasses import dataclass, field

from ..format import finite, float_or_nan


@dataclass(frozen=True)
class TestResult:
    """One omnibus test on the base model's residuals."""

    name: str
    statistic: float
    df: str
    p: float
    p_adjusted: float = float("nan")
    note: str = ""

    def to_dict(self) -> dict:
        return {"name": self.name, "statistic": finite(self.statistic), "df": self.df, "p": finite(self.p),
                "p_adjusted": finite(self.p_adjusted), "note": self.note}

    @classmethod
    def from_dict(cls, d: dict) -> "TestResult":
        return cls(str(d["name"]), float_or_nan(d.get("statistic")), str(d.get("df", "")), float_or_nan(d.get("p")),
                   float_or_nan(d.get("p_adjusted")), str(d.get("note", "")))


@dataclass(frozen=True)
class EffectCoefficient:
    """One fitted coefficient of an added effect (units: response per unit of the effect's column)."""

    name: str
    estimate: float
    se: float
    ci_low: float
    ci_high: float

    def to_dict(self) -> dict:
        return {"name": self.name, "estimate": finite(self.estimate), "se": finite(self.se),
                "ci_low": finite(self.ci_low), "ci_high": finite(self.ci_high)}

    @classmethod
    def from_dict(cls, d: dict) -> "EffectCoefficient":
        return cls(str(d.get("name", "")), float_or_nan(d.get("estimate")), float_or_nan(d.get("se")), float_or_nan(d.get("ci_low")),
                   float_or_nan(d.get("ci_high")))


@dataclass(frozen=True)
class OutlierRecord:
    """A run whose externally studentised residual under the base model rejects in the detection
    family; it is left out of the search. ``run`` is its 1-based row in the data; ``row`` 0-based."""

    run: int
    studentized_residual: float
    p_adjusted: float
    row: int
    note: str = ""      # set when found only with this effect in the model (the second look)

    def to_dict(self) -> dict:
        d = {"run": self.run, "studentized_residual": finite(self.studentized_residual),
             "p_adjusted": finite(self.p_adjusted)}
        if self.note:
            d["with_effect"] = self.note
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "OutlierRecord":
        run = int(d["run"])
        return cls(run, float_or_nan(d.get("studentized_residual")), float_or_nan(d.get("p_adjusted")), run - 1,
                   str(d.get("with_effect", "")))


@dataclass(frozen=True)
class CorrelatedRecord:
    """A candidate correlated with an added effect: the canonical correlation of their columns after
    the model they were scored against, and each one's partial F p value given the other."""

    kind: str
    label: str
    column: str | None
    correlation: float
    p_effect_given_other: float
    p_other_given_effect: float
    note: str = ""      # set for a column that was not a candidate (a row-number column), saying why

    def to_dict(self) -> dict:
        d = {"kind": self.kind, "label": self.label}
        if self.column is not None:
            d["column"] = self.column
        d.update({"correlation": finite(self.correlation), "p_effect_given_other": finite(self.p_effect_given_other),
                  "p_other_given_effect": finite(self.p_other_given_effect)})
        if self.note:
            d["note"] = self.note
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "CorrelatedRecord":
        return cls(str(d["kind"]), str(d["label"]), d.get("column"), float_or_nan(d.get("correlation")),
                   float_or_nan(d.get("p_effect_given_other")), float_or_nan(d.get("p_other_given_effect")),
                   str(d.get("note") or ""))


@dataclass(frozen=True)
class EffectRecord:
    """A candidate effect as reported: what it is, how it scored, and (if added) its estimate."""

    kind: str
    label: str
    key: str
    term: dict | None = None
    column: str | None = None
    transform: str | None = None
    statistic: float = float("nan")
    p: float = float("nan")
    p_adjusted: float = float("nan")
    vif: float = float("nan")
    selection_frequency: float = float("nan")
    coefficients: tuple[EffectCoefficient, ...] = ()
    note: str = ""
    correlated: tuple[CorrelatedRecord, ...] = ()

    def identity(self) -> dict:
        d = {"kind": self.kind, "label": self.label}
        if self.term is not None:
            d["term"] = dict(self.term)
        if self.column is not None:
            d["column"] = self.column
        if self.transform is not None:
            d["transform"] = self.transform
        return d

    def to_dict(self) -> dict:
        d = self.identity()
        d.update({"statistic": finite(self.statistic), "p": finite(self.p), "p_adjusted": finite(self.p_adjusted),
                  "vif": finite(self.vif), "selection_frequency": finite(self.selection_frequency)})
        if self.coefficients:
            d["coefficients"] = [c.to_dict() for c in self.coefficients]
            if len(self.coefficients) == 1:
                c = self.coefficients[0]
                d.update({"estimate": finite(c.estimate), "ci_low": finite(c.ci_low), "ci_high": finite(c.ci_high)})
        if self.correlated:
            d["correlated"] = [c.to_dict() for c in self.correlated]
        if self.note:
            d["note"] = self.note
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "EffectRecord":
        """The record of ``to_dict``; the candidate's internal key is not written, so it is its label."""
        coefs = tuple(EffectCoefficient.from_dict(c) for c in d.get("coefficients") or ())
        return cls(str(d["kind"]), str(d["label"]), str(d["label"]), d.get("term"), d.get("column"), d.get("transform"),
                   float_or_nan(d.get("statistic")), float_or_nan(d.get("p")), float_or_nan(d.get("p_adjusted")), float_or_nan(d.get("vif")),
                   float_or_nan(d.get("selection_frequency")), coefs, str(d.get("note", "")),
                   tuple(CorrelatedRecord.from_dict(c) for c in d.get("correlated") or ()))


@dataclass(frozen=True)
class ErrorSummary:
    """Error of a model in the response's own units: in-sample RMSE, PRESS (sum of squared
    leave-one-out residuals) and repeated K-fold cross-validated RMSE."""

    rmse: float
    cv_rmse: float
    press: float

    def to_dict(self) -> dict:
        return {"rmse": finite(self.rmse), "cv_rmse": finite(self.cv_rmse), "press": finite(self.press)}

    @classmethod
    def from_dict(cls, d: dict) -> "ErrorSummary":
        return cls(float_or_nan(d.get("rmse")), float_or_nan(d.get("cv_rmse")), float_or_nan(d.get("press")))


@dataclass(frozen=True)
class SkippedCandidate:
    kind: str
    label: str
    reason: str

    def to_dict(self) -> dict:
        return {"kind": self.kind, "label": self.label, "reason": self.reason}

    @classmethod
    def from_dict(cls, d: dict) -> "SkippedCandidate":
        return cls(str(d["kind"]), str(d["label"]), str(d.get("reason", "")))


@dataclass(frozen=True)
class Diagnosis:
    """Everything ``diagnose`` found for one response."""

    response: str
    mode: str                                   # "refit" or "model"
    base_label: str
    n_runs: int
    tests: tuple[TestResult, ...]
    detected: bool                              # some effect test of the detection family rejects after Holm
    effects: tuple[EffectRecord, ...]           # accepted, in the order added
    ambiguous: tuple[tuple[EffectRecord, ...], ...]
    rejected: tuple[EffectRecord, ...]          # significant on the full data but failed the CV checks
    scores: tuple[EffectRecord, ...]            # first-step scores of every estimable candidate
    skipped: tuple[SkippedCandidate, ...]
    error_before: ErrorSummary
    error_after: ErrorSummary
    conclusion: str
    cv_folds: int
    cv_repeats: int
    alpha: float
    residuals_before: tuple[float, ...] = field(default=(), repr=False)
    residuals_after: tuple[float, ...] = field(default=(), repr=False)
    fitted_before: tuple[float, ...] = field(default=(), repr=False)
    fitted_after: tuple[float, ...] = field(default=(), repr=False)
    outliers: tuple[OutlierRecord, ...] = ()   # runs left out of the search (in the detection family)
    error_before_all_runs: ErrorSummary | None = None  # the base model on every run, when some were left out

    def to_dict(self) -> dict:
        return {
            "response": self.response,
            "mode": self.mode,
            "base": self.base_label,
            "n_runs": self.n_runs,
            "n_runs_used": self.n_runs - len(self.outliers),
            "tests": [t.to_dict() for t in self.tests],
            "detected": self.detected,
            "outliers": [o.to_dict() for o in self.outliers],
            "effects": [e.to_dict() for e in self.effects],
            "ambiguous": [[e.to_dict() for e in group] for group in self.ambiguous],
            "error_before": self.error_before.to_dict(),
            "error_after": self.error_after.to_dict(),
            **({"error_before_all_runs": self.error_before_all_runs.to_dict()} if self.error_before_all_runs else {}),
            "conclusion": self.conclusion,
            "rejected": [e.to_dict() for e in self.rejected],
            "candidates": [e.to_dict() for e in self.scores],
            "skipped": [s.to_dict() for s in self.skipped],
            "cv": {"folds": self.cv_folds, "repeats": self.cv_repeats},
            "alpha": self.alpha,
        }

    @classmethod
    def from_dict(cls, d: dict) -> "Diagnosis":
        """A diagnosis read back from its JSON form (``rsm diagnose --json``, one response's object).
        The per-run residuals and fitted values are not in the JSON; they come back empty."""
        cv = d.get("cv") or {}
        before_all = d.get("error_before_all_runs")
        return cls(str(d["response"]), str(d.get("mode", "refit")), str(d.get("base", "")), int(d["n_runs"]),
                   tuple(TestResult.from_dict(t) for t in d.get("tests") or ()), bool(d.get("detected")),
                   tuple(EffectRecord.from_dict(e) for e in d.get("effects") or ()),
                   tuple(tuple(EffectRecord.from_dict(e) for e in g) for g in d.get("ambiguous") or ()),
                   tuple(EffectRecord.from_dict(e) for e in d.get("rejected") or ()),
                   tuple(EffectRecord.from_dict(e) for e in d.get("candidates") or ()),
                   tuple(SkippedCandidate.from_dict(x) for x in d.get("skipped") or ()),
                   ErrorSummary.from_dict(d["error_before"]), ErrorSummary.from_dict(d["error_after"]),
                   str(d.get("conclusion", "")), int(cv.get("folds", 0)), int(cv.get("repeats", 0)),
                   float(d.get("alpha", 0.05)), outliers=tuple(OutlierRecord.from_dict(o) for o in d.get("outliers") or ()),
                   error_before_all_runs=ErrorSummary.from_dict(before_all) if isinstance(before_all, dict) else None)

    TABLES = ("tests", "outliers", "effects", "candidates", "errors")
    # the columns of a table that has no rows (an empty table still says what it would hold)
    EMPTY_COLUMNS = {"tests": ("name", "statistic", "df", "p", "p_adjusted", "note"),
                     "outliers": ("run", "studentized_residual", "p_adjusted"),
                     "effects": ("kind", "label", "statistic", "p", "p_adjusted", "vif", "selection_frequency",
                                 "estimate", "ci_low", "ci_high"),
                     "candidates": ("kind", "label", "statistic", "p", "p_adjusted", "vif", "selection_frequency")}

    def to_frame(self, table: str = "effects"):
        """One of the diagnosis's tables as a DataFrame: ``tests`` (the detection family),
        ``outliers``, ``effects`` (added, in order), ``candidates`` (first-step scores) or ``errors``
        (RMSE, cross-validated RMSE and PRESS before and after, in response units)."""
        import pandas as pd

        if table == "tests":
            rows = [t.to_dict() for t in self.tests]
        elif table == "outliers":
            rows = [o.to_dict() for o in self.outliers]
        elif table in ("effects", "candidates"):
            records = self.effects if table == "effects" else self.scores
            rows = [{k: v for k, v in e.to_dict().items() if k not in ("coefficients", "correlated", "term")}
                    for e in records]
        elif table == "errors":
            errors = [("base", self.error_before), ("final", self.error_after)]
            if self.error_before_all_runs is not None:
                errors.append(("base, every run", self.error_before_all_runs))
            rows = [{"model": name, **e.to_dict()} for name, e in errors]
        else:
            raise ValueError(f"table must be one of {', '.join(self.TABLES)}, not {table!r}")
        return pd.DataFrame(rows) if rows else pd.DataFrame(columns=list(self.EMPTY_COLUMNS[table]))
