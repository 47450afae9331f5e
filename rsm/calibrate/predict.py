"""Predictions of the measured quantities: the predictor contract and the evaluator on top of it.

A **predictor** answers a batch of point requests, each ``(params, inputs)`` with ``params`` the
model's parameter overrides (name -> value, on top of the predictor's own defaults) and
``inputs`` = ``(angle_deg, pull_mm_s, twist_rad_s)``, with one mapping per request from point
quantity name to value (None when the model gives none, e.g. no separation). Handing the whole
batch over at once lets a solver-backed predictor spread it over workers and reuse stored runs
(``rsm.calibrate.solver_backend``); a closed-form model just loops (``PointwisePredictor``).

The **evaluator** turns a model state (parameter overrides from the effects being fitted) into
the predicted value of every measurement row: it adds each row's setup (which wins for what it
names) and the specimen's own parameters (the row's parameter columns, which win over both),
expands angle-sweep quantities into their points, asks the predictor only for what it has not
answered before in this process, and reduces the sweeps.
"""
from __future__ import annotations

from typing import Callable, Mapping, Protocol, Sequence

import numpy as np

from .measurements import MeasurementSet
from .quantities import QUANTITIES, SWEEP_ANGLES_DEG, sweep_extremum

Inputs = tuple  # (angle_deg, pull_mm_s, twist_rad_s)


class Predictor(Protocol):
    quantities: frozenset      # the point quantities it predicts (rows of others are not used)

    def predict(self, requests: Sequence[tuple[Mapping, Inputs]]) -> list[Mapping[str, float | None]]:
        ...


def predictable(data: MeasurementSet, quantities) -> tuple[MeasurementSet, MeasurementSet]:
    """``data`` split into the rows whose quantity the predictor gives (a sweep: its point
    quantity) and the rest."""
    from dataclasses import replace

    def ok(r):
        spec = QUANTITIES[r.quantity]
        return (spec.of if spec.sweep else r.quantity) in quantities
    return (replace(data, rows=tuple(r for r in data.rows if ok(r))),
            replace(data, rows=tuple(r for r in data.rows if not ok(r))))


class PointwisePredictor:
    """A predictor from a function ``fn(params: dict, inputs: tuple) -> {quantity: value}``."""

    def __init__(self, fn: Callable[[dict, Inputs], Mapping[str, float | None]], quantities=None):
        self.fn = fn
        self.quantities = frozenset(quantities if quantities is not None else QUANTITIES)
        self.calls = 0

    def predict(self, requests):
        self.calls += len(requests)
        return [self.fn(dict(params), tuple(inputs)) for params, inputs in requests]


def _key(params: Mapping) -> tuple:
    return tuple(sorted(params.items()))


class Evaluator:
    """Predicted values of ``data``'s rows for any number of parameter states, batched and memoised."""

    def __init__(self, data: MeasurementSet, predictor: Predictor, base: Mapping | None = None):
        self.data = data
        self.predictor = predictor
        self.base = dict(base or {})
        self.setups = {s.name: s.as_dict() for s in data.setups}
        self.cache: dict = {}
        self.requested = 0       # point requests handed to the predictor (cache misses)
        self._points = []        # per row: the point inputs it needs
        for row in data.rows:
            c = row.condition
            if QUANTITIES[row.quantity].sweep:
                self._points.append([(a, c.pull_mm_s, c.twist_rad_s) for a in SWEEP_ANGLES_DEG])
            else:
                self._points.append([(c.angle_deg, c.pull_mm_s, c.twist_rad_s)])

    def _params(self, overrides: Mapping, condition) -> tuple:
        """A row's parameters: the base, the state's overrides, the row's setup, and the specimen's
        own values (the row's parameter columns), each winning over the ones before."""
        return _key({**self.base, **overrides, **self.setups.get(condition.setup, {}), **condition.parameters()})

    def predict(self, states: Sequence[Mapping]) -> np.ndarray:
        """``len(states) x len(rows)`` predicted values (NaN where the model gives none)."""
        needed = {}
        plan = []
        for overrides in states:
            row_plan = []
            for row, points in zip(self.data.rows, self._points):
                pkey = self._params(overrides, row.condition)
                keys = [(pkey, p) for p in points]
                for k in keys:
                    if k not in self.cache and k not in needed:
                        needed[k] = None
                row_plan.append(keys)
            plan.append(row_plan)
        if needed:
            todo = list(needed)
            answers = self.predictor.predict([(dict(pkey), inputs) for pkey, inputs in todo])
            if len(answers) != len(todo):
                raise RuntimeError(f"the predictor answered {len(answers)} of {len(todo)} requests")
            self.cache.update(zip(todo, answers))
            self.requested += len(todo)
        out = np.full((len(states), len(self.data.rows)), np.nan)
        for i, row_plan in enumerate(plan):
            for j, (row, keys) in enumerate(zip(self.data.rows, row_plan)):
                spec = QUANTITIES[row.quantity]
                if spec.sweep:
                    values = [self.cache[k].get(spec.of) for k in keys]
                    value = sweep_extremum(SWEEP_ANGLES_DEG, values, spec.reduce)
                else:
                    value = self.cache[keys[0]].get(row.quantity)
                out[i, j] = np.nan if value is None else float(value)
        return out

    def sweep_values(self, overrides: Mapping, j: int) -> list | None:
        """Row ``j``'s curve over ``SWEEP_ANGLES_DEG`` in the state ``overrides`` (already
        predicted; None for a point row)."""
        row = self.data.rows[j]
        spec = QUANTITIES[row.quantity]
        if not spec.sweep:
            return None
        pkey = self._params(overrides, row.condition)
        return [self.cache[(pkey, point)].get(spec.of) for point in self._points[j]]

    def why(self, overrides: Mapping, j: int) -> str:
        """Why row ``j`` has no value in the state ``overrides`` (already predicted): the status and
        reason of the first of its solves that did not end in a pick, or '' if it has a value."""
        row = self.data.rows[j]
        spec = QUANTITIES[row.quantity]
        quantity = spec.of if spec.sweep else row.quantity
        pkey = self._params(overrides, row.condition)
        for point in self._points[j]:
            answer = self.cache.get((pkey, point))
            if answer is None:
                return "not predicted"
            if answer.get(quantity) is None:
                status, reason = answer.get("status"), answer.get("reason")
                at = f" at {point[0]:g} deg" if spec.sweep else ""
                if status is None:
                    return f"no value{at}"
                if status == "ok":
                    return f"the run{at} gives no {quantity}"
                return f"{status}{at}: {reason}" if reason else f"{status}{at}"
        return ""
