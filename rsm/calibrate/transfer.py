"""Calibrate on one part of a data set and predict the other (issue 13, acceptance 3).

``transfer(train, test, predictor, candidates)`` runs the loop (``rsm.calibrate.loop``) on
``train`` and predicts every row of ``test`` with the starting and with the calibrated
parameters; the error measure is the RMS relative difference per quantity, sqrt(mean(((pred -
y) / y)^2)) over the test rows the model answers (a row it does not answer -- no separation, a
failed solve -- is counted, not dropped silently).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from .loop import Settings, calibrate
from .measurements import MeasurementSet
from .predict import Evaluator


def combine(*sets: MeasurementSet, path: str = "<combined>") -> MeasurementSet:
    """One measurement set from several (rows in order; their setups merged by name)."""
    setups = {s.name: s for ms in sets for s in ms.setups}
    return MeasurementSet(path, tuple(r for ms in sets for r in ms.rows), tuple(setups.values()))


def rms_relative(rows, predicted) -> dict:
    """Per quantity: the RMS relative difference over the rows with a prediction, and the count of
    rows without one."""
    out = {}
    for q in dict.fromkeys(r.quantity for r in rows):
        idx = [i for i, r in enumerate(rows) if r.quantity == q]
        rel = np.array([(predicted[i] - rows[i].value) / rows[i].value for i in idx])
        ok = ~np.isnan(rel)
        out[q] = {"rms_rel": float(np.sqrt(np.mean(rel[ok] ** 2))) if ok.any() else None,
                  "n": int(ok.sum()), "missing": int((~ok).sum())}
    return out


def transfer(train: MeasurementSet, test: MeasurementSet, predictor, candidates, base: dict | None = None,
             settings: Settings = Settings()) -> dict:
    """The loop on ``train``; ``test``'s rows predicted before (``base``) and after (calibrated)."""
    result = calibrate(train, predictor, candidates, base, settings)
    calibrated = {**(base or {}), **result.parameters}
    before = Evaluator(test, predictor, base).predict([{}])[0]
    after = Evaluator(test, predictor, calibrated).predict([{}])[0]
    rows = [{"group": r.group, "angle_deg": r.condition.angle_deg, "pull_mm_s": r.condition.pull_mm_s,
             "twist_rad_s": r.condition.twist_rad_s, "quantity": r.quantity, "value": r.value,
             "before": None if np.isnan(b) else float(b), "after": None if np.isnan(a) else float(a)}
            for r, b, a in zip(test.rows, before, after)]
    return {"calibration": result, "parameters": calibrated, "rows": rows,
            "test_before": rms_relative(test.rows, before), "test_after": rms_relative(test.rows, after)}


def split_by_twist(data: MeasurementSet) -> tuple[MeasurementSet, MeasurementSet]:
    """``data``'s rows without twist (and sweeps at zero twist) and those with twist."""
    return (replace(data, rows=tuple(r for r in data.rows if r.condition.twist_rad_s == 0)),
            replace(data, rows=tuple(r for r in data.rows if r.condition.twist_rad_s != 0)))
