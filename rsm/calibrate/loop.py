"""Forward selection of physical effects against measurements (issue 13's loop).

The rule, at each step with the current model M (the effects added so far, refitted) and the
m candidates not yet in it:

1. **Fit** each candidate C jointly with M's effects (bounded least squares on the weighted
   residuals, started from the best point of a grid over C's parameters).
2. **Noise test.** The drop of the weighted residual sum of squares, L = S(M) - S(M + C), is
   compared with chi-square(p_C), p_C = C's number of parameters: what measurement noise alone
   gives when C is absent (Wilks; conservative when C's off value is on a bound). C passes when
   P(chi2(p_C) > L) < alpha / m (Bonferroni over the step's m candidates).
   A discrete effect (e.g. the fruit's tilt held or free) is "fitted" by trying each of its
   settings other than off, the model's continuous parameters refitted each time; it counts
   one degree of freedom per parameter.
3. **Held-out test.** The leave-one-group-out weighted RMS error of M + C must be below M's.
   **No lost predictions.** A row the model gives no value for (no separation within the run's
   time, or a failed solve) counts in a fit as a residual of ``fitting.MISSING_Z`` sd, a floor
   that keeps the least squares finite, not an estimate of the miss. So C is not added when its
   fit, in sample or held out, gives no value for a row that M predicts: else a candidate that
   makes a badly predicted row vanish would gain its residual (seen on the paper's data: a 125 mm
   branch "explained" the lab's 90 deg failure displacement, 53 sd off, by no longer separating).
   The refusal names the lines, each with its solve's status and reason (``Evaluator.why``).
4. The candidate that passes both with the smallest held-out error is **added**; the loop then
   repeats from M + C. It stops when no candidate passes (or at ``max_effects``).
5. **Ambiguous.** When another candidate that passes both tests (noise and held-out) fits within
   chi2_1(1 - alpha) of the best one's residual sum, the data cannot tell them apart; with
   ``ambiguity="stop"`` (default) none of them is added, they are reported as ambiguous and the
   loop stops; with ``"add_best"`` the best is added and the ambiguity reported. A candidate
   whose held-out error does not improve is no rival, however well it fits in sample: it has
   already failed the rule (``choose``).
6. **Unexplained.** Rows whose held-out weighted residual under the final model exceeds the
   two-sided normal quantile at alpha / n (Bonferroni over the n rows).

Residuals are weighted by each row's standard error (``rsm.calibrate.noise``): by its sd when
the file gives one, relative to its value (a stated relative noise) when not; each residual in
the result says which.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import stats

from ..errors import RsmInputError
from .effects import Effect
from .fitting import FitResult, Problem, heldout_choice
from .measurements import MeasurementSet
from .noise import noise_model
from .predict import Evaluator, Predictor, predictable
from .quantities import QUANTITIES, SWEEP_ANGLES_DEG, sweep_runner_up
from .result import CalibrationResult, quantity_errors, residual_rows

RULE = ("add the candidate with the lowest leave-one-group-out weighted RMS error among those whose "
        "drop in weighted residual sum of squares exceeds the chi-square(p) quantile at alpha/m "
        "(Bonferroni over the m candidates of the step) and whose held-out error is below the "
        "current model's, and which, in sample and held out, gives a value for every row the current model "
        "predicts; report as ambiguous the candidates passing both tests whose residual sum is "
        "within the chi-square(1) quantile at 1-alpha of the best one's")


@dataclass(frozen=True)
class Settings:
    alpha: float = 0.05
    relative_noise: float | None = None    # None: estimated from the data's replicates
    max_effects: int | None = None
    scan_points: int = 7                   # grid points per parameter for the start of each fit ...
    scan_points_single: int = 15           # ... of a one-parameter effect (a threshold effect such as
                                           # grip_slip has a narrow window between 7 points)
    ambiguity: str = "stop"                # "stop" or "add_best"
    fd_step: float = 1e-3                  # forward-difference step, as a fraction of each range


@dataclass
class _Step:
    effect: Effect
    fit: FitResult | None = None
    lr: float = 0.0
    p_value: float = 1.0
    heldout_rmse: float | None = None
    heldout_pred: np.ndarray | None = None
    reason: str = ""
    extra: dict = field(default_factory=dict)
    trial: Problem | None = None          # the model with this candidate on
    options: list = field(default_factory=list)   # a discrete candidate: one Problem per setting
    assignment: dict = field(default_factory=dict)  # a discrete candidate: its best setting


def _rms(z) -> float:
    return float(np.sqrt(np.mean(np.asarray(z) ** 2)))


def _lost_lines(data: MeasurementSet, current: np.ndarray, trial: np.ndarray, why=None) -> str:
    """The data lines (comma-separated; '' if none) that ``current`` predicts and ``trial`` does
    not. With ``why`` (row index -> reason), the lines are grouped by the reason, each group
    followed by it in parentheses; without, by the generic one."""
    lost = np.flatnonzero(np.isnan(trial) & ~np.isnan(current))
    if not lost.size:
        return ""
    by_reason: dict[str, list[str]] = {}
    for j in lost:
        reason = (why(j) if why is not None else "") or "no separation or a failed solve"
        by_reason.setdefault(reason, []).append(str(data.rows[j].line))
    return "; ".join(f"{', '.join(lines)} ({reason})" for reason, lines in by_reason.items())


def _drop_by_line(data: MeasurementSet, z_before: np.ndarray, z_after: np.ndarray) -> list[dict]:
    """Each row's part of a candidate's drop in the weighted residual sum (z_before^2 - z_after^2;
    the parts add up to the drop), largest change first, rows that did not move left out: which
    measurements carry the evidence for the effect."""
    drop = np.asarray(z_before, float) ** 2 - np.asarray(z_after, float) ** 2
    order = np.argsort(-np.abs(drop), kind="stable")
    return [{"line": data.rows[j].line, "group": data.rows[j].group, "quantity": data.rows[j].quantity,
             "drop": float(drop[j])} for j in order if drop[j] != 0.0]


def choose(steps, heldout: float, margin: float):
    """The step's decision: (best, rivals, tied). ``eligible`` candidates pass the noise test
    (drop above their threshold) and the held-out test (held-out error below ``heldout``, the
    current model's); ``best`` is the eligible one with the lowest held-out error (None if none
    is eligible), ``rivals`` the other eligible ones, and ``tied`` those rivals whose residual sum
    is within ``margin`` of the best one's either way (the data cannot tell them apart; a rival that
    fits far better in sample but worse held out is no tie: the held-out error decides)."""
    eligible = [s for s in steps if s.fit is not None and s.extra and s.lr > s.extra["chi2_threshold"]
                and s.heldout_rmse is not None and s.heldout_rmse < heldout]
    if not eligible:
        return None, [], []
    best = min(eligible, key=lambda s: (s.heldout_rmse, s.fit.cost))
    rivals = [s for s in eligible if s is not best]
    tied = [s for s in rivals if abs(s.fit.cost - best.fit.cost) < margin]
    return best, rivals, tied


def require_groups(data: MeasurementSet, candidates) -> None:
    """Candidates are tested held out, one group left out at a time: that needs two groups (a
    refit without the only group would have no data, and its 'held-out' error be the in-sample one)."""
    groups = data.groups()
    if candidates and len(groups) < 2:
        raise RsmInputError(f"the measurements have one group ({groups[0]}); the held-out test of a candidate "
                            "leaves one group out at a time and needs at least two")


def calibrate(data: MeasurementSet, predictor: Predictor, candidates: tuple[Effect, ...],
              base: dict | None = None, settings: Settings = Settings()) -> CalibrationResult:
    """Run the loop on ``data`` with ``predictor``, starting from the parameters ``base``."""
    if settings.ambiguity not in ("stop", "add_best"):
        raise RsmInputError(f"ambiguity {settings.ambiguity!r} must be stop or add_best")
    names = [c.name for c in candidates]
    if len(set(names)) != len(names):
        raise RsmInputError("a candidate effect is given twice")
    data, not_used = predictable(data, getattr(predictor, "quantities", QUANTITIES))
    if not data.rows:
        raise RsmInputError("no measurements of a quantity the model predicts")
    noise = noise_model(data, settings.relative_noise)
    y = np.array([r.value for r in data.rows], float)
    evaluator = Evaluator(data, predictor, base)
    group_names = data.groups()
    require_groups(data, candidates)
    groups = [np.array([i for i, r in enumerate(data.rows) if r.group == g]) for g in group_names]
    n = len(y)

    fixed: dict = {}   # the values chosen for the discrete effects added so far

    def problem(effects, extra=None):
        return Problem(evaluator, y, noise.sigma, tuple(effects), settings.fd_step, {**fixed, **(extra or {})})

    current: list[Effect] = []
    model = problem(current)
    fit = model.fit(np.zeros(0))
    before_pred = fit.predicted
    heldout_pred = model.heldout(fit.values, groups)
    heldout = _rms(model.weighted(heldout_pred))
    before = {"predicted": before_pred, "heldout": heldout_pred}

    added, ambiguous, rejected_last = [], [], {}
    remaining = list(candidates)
    while remaining and (settings.max_effects is None or len(current) < settings.max_effects):
        m = len(remaining)
        steps = []
        for cand in remaining:
            step = _Step(cand)
            steps.append(step)
            try:
                if cand.discrete:
                    # a discrete effect: each setting other than off, the model's parameters refitted
                    step.options = [problem(current + [cand], a) for a in cand.assignments()]
                    fits = [pr.fit(fit.values) for pr in step.options]
                    best_i = int(np.argmin([f.cost for f in fits]))
                    step.trial, step.fit = step.options[best_i], fits[best_i]
                    step.assignment = cand.assignments()[best_i]
                else:
                    step.trial = problem(current + [cand])
                    k = model.size
                    x_start = np.concatenate([fit.values, np.array(cand.off_values(), float)])
                    points = settings.scan_points_single if len(cand.parameters) == 1 else settings.scan_points
                    x_start = step.trial.scan_start(x_start, slice(k, step.trial.size), points,
                                                    keep=~np.isnan(fit.predicted))
                    step.fit = step.trial.fit(x_start)
            except RsmInputError as exc:
                step.reason = str(exc)
                step.fit = None
                continue
            lost = _lost_lines(data, fit.predicted, step.fit.predicted,
                               lambda j: step.trial.why(step.fit.values, j))
            if lost:
                step.reason = (f"its fit gives no value for line(s) {lost}, which the current model "
                               "predicts: a residual it no longer has is not a better fit")
                continue
            step.lr = max(0.0, fit.cost - step.fit.cost)
            dof = len(cand.parameters)
            step.p_value = float(stats.chi2.sf(step.lr, dof))
            threshold = float(stats.chi2.isf(settings.alpha / m, dof))
            step.extra = {"chi2_drop": step.lr, "chi2_threshold": threshold, "p_value": step.p_value,
                          "bonferroni_m": m}
            if step.lr <= threshold:
                step.reason = (f"the weighted residual sum drops by {step.lr:.3g}, within noise "
                               f"(chi-square({dof}) threshold {threshold:.3g} at alpha/{m}; p = {step.p_value:.3g})")
                continue
            why = None
            if cand.discrete:
                step.heldout_pred = heldout_choice(step.options, step.fit.values, groups)
            else:
                step.heldout_pred, refits = step.trial.heldout_fits(step.fit.values, groups)
                why = lambda j, trial=step.trial, refits=refits: trial.why(refits[j], j)  # noqa: E731
            lost = _lost_lines(data, heldout_pred, step.heldout_pred, why)
            if lost:
                step.reason = (f"held out, it gives no value for line(s) {lost}, which the current model "
                               "predicts held out")
                continue
            step.heldout_rmse = _rms(step.trial.weighted(step.heldout_pred))
            if step.heldout_rmse >= heldout:
                step.reason = (f"fits better in sample (drop {step.lr:.3g}) but its held-out error does not "
                               f"improve ({heldout:.4g} -> {step.heldout_rmse:.4g})")
        for s in steps:
            rejected_last[s.effect.name] = s.reason
        best, rivals, tied = choose(steps, heldout, float(stats.chi2.isf(settings.alpha, 1)))
        if best is None:
            break
        for s in rivals:
            rejected_last[s.effect.name] = (f"passed, but {best.effect.name} has the lower held-out error "
                                            f"({best.heldout_rmse:.4g} against {s.heldout_rmse:.4g})")
        if tied:
            ambiguous.append(sorted([best.effect.name] + [s.effect.name for s in tied]))
            for s in [best] + tied:
                rejected_last.pop(s.effect.name, None)
            if settings.ambiguity == "stop":
                break
        trial = best.trial
        intervals, corr = trial.interval(best.fit, n)
        k = model.size
        if best.effect.discrete:
            values = dict(best.assignment)
            interval = {name: [v, v] for name, v in values.items()}  # a choice, not an estimate
        else:
            values = {p.name: float(v) for p, v in zip(best.effect.parameters, best.fit.values[k:])}
            interval = {p.name: iv for p, iv in zip(best.effect.parameters, intervals[k:])}
        added.append({
            "effect": best.effect.name,
            "parameters": values,
            "interval": interval,
            "heldout_rmse_before": heldout,
            "heldout_rmse_after": best.heldout_rmse,
            "refitted": {p.name: float(v) for p, v in zip(model.parameters, best.fit.values[:k])},
            "correlations": {"parameters": [p.name for p in trial.parameters], "matrix": corr.tolist()},
            **best.extra,
            "drop_by_line": _drop_by_line(data, fit.z, best.fit.z),
        })
        rejected_last.pop(best.effect.name, None)
        current.append(best.effect)
        if best.effect.discrete:
            fixed.update(best.assignment)
        remaining = [c for c in remaining if c is not best.effect]
        model, fit, heldout, heldout_pred = trial, best.fit, best.heldout_rmse, best.heldout_pred

    ambiguous_names = {name for group in ambiguous for name in group}
    added_names = {a["effect"] for a in added}
    rejected = [{"effect": name, "reason": reason} for name, reason in rejected_last.items()
                if name not in added_names and name not in ambiguous_names]
    after = {"predicted": fit.predicted, "heldout": heldout_pred}
    z_heldout = model.weighted(heldout_pred)
    z_crit = float(stats.norm.isf(settings.alpha / (2 * n)))
    rows = residual_rows(data, noise, before, after, model)
    final = model.overrides(fit.values)
    for j, row in enumerate(data.rows):
        curve = evaluator.sweep_values(final, j)
        if curve is not None:
            spec = QUANTITIES[row.quantity]
            rows[j]["sweep_runner_up"] = sweep_runner_up(SWEEP_ANGLES_DEG, curve, spec.reduce)
    unexplained = [dict(r, heldout_z=float(z)) for r, z in zip(rows, z_heldout) if abs(z) > z_crit]
    return CalibrationResult(
        effects_added=tuple(added), ambiguous=tuple(tuple(a) for a in ambiguous), rejected=tuple(rejected),
        residuals=tuple(rows),
        error_before=quantity_errors(data, y, before), error_after=quantity_errors(data, y, after),
        unexplained=tuple(unexplained),
        parameters=model.overrides(fit.values),
        noise={"relative_noise": noise.relative_noise, "source": noise.relative_noise_source,
               "weighting": {w: noise.weighting.count(w) for w in ("sd", "relative")}},
        rule={"text": RULE, "alpha": settings.alpha, "ambiguity": settings.ambiguity,
              "unexplained_z": z_crit},
        heldout_rmse={"before": _rms(problem([]).weighted(before["heldout"])), "after": _rms(z_heldout)},
        predictions=evaluator.requested,
        not_used=tuple({"line": r.line, "group": r.group, "quantity": r.quantity, "reason": "the model does not "
                        "predict this quantity"} for r in not_used.rows),
    )
