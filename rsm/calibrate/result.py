"""The calibration's result and its JSON (issue 13's contract)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .measurements import MeasurementSet


def _num(value):
    return None if value is None or not math.isfinite(value) else float(value)


def residual_rows(data: MeasurementSet, noise, before: dict, after: dict, model) -> list[dict]:
    """One entry per measurement row: inputs, quantity, measured, before, after, held-out after."""
    rows = []
    for i, r in enumerate(data.rows):
        rows.append({"line": r.line, "group": r.group, "setup": r.condition.setup, **r.condition.inputs(),
                     "specimen": r.condition.parameters(),
                     "quantity": r.quantity, "measured": r.value, "sigma": float(noise.sigma[i]),
                     "weighting": noise.weighting[i], "before": _num(before["predicted"][i]),
                     "after": _num(after["predicted"][i]), "heldout_after": _num(after["heldout"][i])})
    return rows


def _errors(y, pred):
    ok = ~np.isnan(pred)
    if not ok.any():
        return None, None, int((~ok).sum())
    d = pred[ok] - y[ok]
    rel = d / np.abs(y[ok])
    return float(np.sqrt(np.mean(d ** 2))), float(np.sqrt(np.mean(rel ** 2))), int((~ok).sum())


def quantity_errors(data: MeasurementSet, y: np.ndarray, state: dict) -> dict:
    """Per quantity: rmse (its unit), rel_rmse (of (pred - meas) / meas), their held-out versions,
    the number of rows and of rows the model gave no value for (left out of the errors)."""
    out = {}
    for q in data.quantities():
        idx = np.array([i for i, r in enumerate(data.rows) if r.quantity == q])
        rmse, rel, missing = _errors(y[idx], state["predicted"][idx])
        h_rmse, h_rel, h_missing = _errors(y[idx], state["heldout"][idx])
        out[q] = {"rmse": rmse, "rel_rmse": rel, "heldout_rmse": h_rmse, "heldout_rel_rmse": h_rel,
                  "rows": int(len(idx)), "missing": missing, "heldout_missing": h_missing}
    return out


@dataclass(frozen=True)
class CalibrationResult:
    effects_added: tuple          # in the order added
    ambiguous: tuple              # tuples of effect names the data cannot tell apart
    rejected: tuple               # {"effect", "reason"}
    residuals: tuple              # per measurement row
    error_before: dict            # per quantity
    error_after: dict
    unexplained: tuple            # residual rows beyond what noise explains under the final model
    parameters: dict              # the final model's fitted parameter overrides
    noise: dict
    rule: dict
    heldout_rmse: dict            # weighted, all rows: before and after
    predictions: int              # point predictions requested from the predictor
    not_used: tuple = ()          # rows of quantities the model does not predict

    def to_json(self) -> dict:
        return {"effects_added": list(self.effects_added), "ambiguous": [list(a) for a in self.ambiguous],
                "rejected": list(self.rejected), "residuals": list(self.residuals),
                "error_before": self.error_before, "error_after": self.error_after,
                "unexplained": list(self.unexplained), "parameters": self.parameters, "noise": self.noise,
                "rule": self.rule, "heldout_rmse": self.heldout_rmse, "predictions": self.predictions,
                "not_used": list(self.not_used)}

    @classmethod
    def from_dict(cls, d: dict) -> "CalibrationResult":
        """The result read back from its JSON (``to_json``; the CLI's provenance keys are ignored)."""
        return cls(tuple(d["effects_added"]), tuple(tuple(a) for a in d["ambiguous"]), tuple(d["rejected"]),
                   tuple(d["residuals"]), dict(d["error_before"]), dict(d["error_after"]), tuple(d["unexplained"]),
                   dict(d["parameters"]), dict(d["noise"]), dict(d["rule"]), dict(d["heldout_rmse"]),
                   int(d["predictions"]), tuple(d.get("not_used") or ()))

    TABLES = ("residuals", "errors", "unexplained", "rejected")

    def to_frame(self, table: str = "residuals"):
        """``residuals`` (one row per measurement), ``errors`` (per quantity, before and after),
        ``unexplained`` or ``rejected`` as a DataFrame."""
        import pandas as pd

        if table == "errors":
            return pd.DataFrame([{"quantity": q, "when": when, **e} for when, errs in
                                 (("before", self.error_before), ("after", self.error_after)) for q, e in errs.items()])
        rows = {"residuals": self.residuals, "unexplained": self.unexplained, "rejected": self.rejected}.get(table)
        if rows is None:
            raise ValueError(f"table must be one of {', '.join(self.TABLES)}, not {table!r}")
        return pd.DataFrame(list(rows))
