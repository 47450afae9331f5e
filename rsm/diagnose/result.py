"""Frozen result records of ``rsm diagnose`` and their JSON form."""
from __future__ import annotations

from dataclasses import dataclass, field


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
        return {"name": self.name, "statistic": _num(self.statistic), "df": self.df, "p": _num(self.p),
                "p_adjusted": _num(self.p_adjusted), "note": self.note}


@dataclass(frozen=True)
class EffectCoefficient:
    """One fitted coefficient of an added effect (units: response per unit of the effect's column)."""

    name: str
    estimate: float
    se: float
    ci_low: float
    ci_high: float

    def to_dict(self) -> dict:
        return {"name": self.name, "estimate": _num(self.estimate), "se": _num(self.se),
                "ci_low": _num(self.ci_low), "ci_high": _num(self.ci_high)}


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
        d = {"run": self.run, "studentized_residual": _num(self.studentized_residual),
             "p_adjusted": _num(self.p_adjusted)}
        if self.note:
            d["with_effect"] = self.note
        return d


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

    def to_dict(self) -> dict:
        d = {"kind": self.kind, "label": self.label}
        if self.column is not None:
            d["column"] = self.column
        d.update({"correlation": _num(self.correlation), "p_effect_given_other": _num(self.p_effect_given_other),
                  "p_other_given_effect": _num(self.p_other_given_effect)})
        return d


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
        d.update({"statistic": _num(self.statistic), "p": _num(self.p), "p_adjusted": _num(self.p_adjusted),
                  "vif": _num(self.vif), "selection_frequency": _num(self.selection_frequency)})
        if self.coefficients:
            d["coefficients"] = [c.to_dict() for c in self.coefficients]
            if len(self.coefficients) == 1:
                c = self.coefficients[0]
                d.update({"estimate": _num(c.estimate), "ci_low": _num(c.ci_low), "ci_high": _num(c.ci_high)})
        if self.correlated:
            d["correlated"] = [c.to_dict() for c in self.correlated]
        if self.note:
            d["note"] = self.note
        return d


@dataclass(frozen=True)
class ErrorSummary:
    """Error of a model in the response's own units: in-sample RMSE, PRESS (sum of squared
    leave-one-out residuals) and repeated K-fold cross-validated RMSE."""

    rmse: float
    cv_rmse: float
    press: float

    def to_dict(self) -> dict:
        return {"rmse": _num(self.rmse), "cv_rmse": _num(self.cv_rmse), "press": _num(self.press)}


@dataclass(frozen=True)
class SkippedCandidate:
    kind: str
    label: str
    reason: str

    def to_dict(self) -> dict:
        return {"kind": self.kind, "label": self.label, "reason": self.reason}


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


def _num(x):
    """JSON-safe float: NaN and infinities become None."""
    try:
        x = float(x)
    except (TypeError, ValueError):
        return None
    return x if x == x and abs(x) != float("inf") else None
