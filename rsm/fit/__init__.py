"""Response-surface fitting: OLS in coded units with Design-Expert-style ANOVA.

``fit_models(df, factors, responses, order)`` is the API behind ``rsm fit``; it returns a
:class:`FitResult` whose ``responses[name]`` are :class:`~rsm.fit.ols.ResponseFit` objects and
whose ``models[name]`` are :class:`~rsm.fit.model.FittedModel` predictors. Every table is a
DataFrame: ``fit.responses[name].to_frame("anova")`` (or "fit", "coefficients_coded",
"coefficients_actual", "diagnostics", "blocks", "canonical"), ``fit.to_frame()`` the fit
statistics side by side; ``FitResult.from_dict`` reads back what ``to_dict`` (the JSON) holds.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..errors import RsmInputError
from ..factors import Factor
from ..terms import MODEL_ORDERS, model_terms
from .model import FittedModel, load_models  # noqa: F401

# The path of steepest ascent (--path): every point is a root search, and a point beyond ~1e150
# coded units squares to an overflow (--step-size 1e308 gave numpy warnings and null points, exit 0).
# A million times the design's half-range is far past any extrapolation worth reading.
MAX_PATH_STEPS = 1000
MAX_PATH_DISTANCE = 1e6

if TYPE_CHECKING:  # statsmodels and pandas load only when a fit is made, not when a fit is read
    import pandas as pd

    from .ols import ResponseFit


@dataclass(frozen=True, eq=False)
class FitResult:
    factors: tuple[Factor, ...]
    model_order: str
    reduced: bool
    responses: dict[str, ResponseFit]
    data_path: str | None = None
    block_column: str | None = None
    extra: dict = field(default_factory=dict)  # provenance the CLI adds (command, version)
    paths: dict = field(default_factory=dict)  # response -> (direction, [PathPoint]) from add_path
    summaries: dict = field(default_factory=dict)  # response -> rsm.fit.summary.FitSummary (fit_summary=True)
    orders: dict = field(default_factory=dict)     # response -> its model order, when the responses differ

    def order_of(self, response: str) -> str:
        """The polynomial order ``response`` was fitted with (``model_order`` unless it has its own)."""
        return self.orders.get(response, self.model_order)

    @property
    def models(self) -> dict[str, FittedModel]:
        return {name: r.model for name, r in self.responses.items()}

    def add_path(self, direction: str = "ascent", steps: int = 10, step_coded: float = 0.5) -> None:
        """Compute the path of steepest ``direction`` (ascent or descent) of every response's model."""
        from .canonical import steepest_path

        if direction not in ("ascent", "descent"):
            raise RsmInputError("--path must be steepest, ascent or descent")
        if steps < 1:
            raise RsmInputError("--steps must be at least 1")
        if steps > MAX_PATH_STEPS:
            raise RsmInputError(f"--steps {steps} is more than {MAX_PATH_STEPS:,}")
        if not step_coded > 0:
            raise RsmInputError("--step-size must be above 0")
        if not steps * step_coded <= MAX_PATH_DISTANCE:
            raise RsmInputError(f"--steps {steps} of --step-size {step_coded:g} reach a coded distance of "
                                f"{steps * step_coded:g}; at most {MAX_PATH_DISTANCE:g} (the design spans -1 to +1)")
        for name, r in self.responses.items():
            try:
                points = steepest_path(list(r.terms), r.model.coef_coded, r.factors, direction, steps, step_coded)
            except ValueError as exc:
                raise RsmInputError(f"{name}: {exc}") from None
            self.paths[name] = (direction, points)

    def to_dict(self) -> dict:
        """The JSON form ``rsm fit --json`` writes."""
        from .serialise import fit_result_to_dict

        return fit_result_to_dict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "FitResult":
        """A fit read back from its JSON form (statsmodels' results are not stored: ``results`` is None)."""
        from .serialise import fit_result_from_dict

        return fit_result_from_dict(data)

    def to_frame(self) -> "pd.DataFrame":
        """The fit statistics of every response: one row per statistic, one column per response."""
        import pandas as pd

        return pd.DataFrame({name: r.to_frame("fit").set_index("key")["value"] for name, r in self.responses.items()})


def model_orders(order, responses: list[str]) -> dict[str, str]:
    """Each response's polynomial order from ``order``: one of MODEL_ORDERS for all, "suggested"
    (each at its Fit Summary's suggestion, filled in by fit_models), or {response: order} (the
    responses it does not name get the quadratic)."""
    if isinstance(order, str):
        if order not in MODEL_ORDERS + ("suggested",):
            raise RsmInputError(f"--model must be one of {', '.join(MODEL_ORDERS)}, suggested, or "
                                "RESPONSE=ORDER,...")
        return {r: order for r in responses}
    unknown = [r for r in order if r not in responses]
    if unknown:
        raise RsmInputError(f"--model {unknown[0]}=...: {unknown[0]} is not a --response ({', '.join(responses)})")
    bad = [o for o in order.values() if o not in MODEL_ORDERS + ("suggested",)]
    if bad:
        raise RsmInputError(f"--model order {bad[0]!r} must be one of {', '.join(MODEL_ORDERS)} or suggested")
    return {r: order.get(r, "quadratic") for r in responses}


def fit_models(df: pd.DataFrame, factors: list[Factor | str], responses: list[str], order="quadratic",
               reduce: bool = False, alpha_out: float = 0.1, data_path: str | None = None,
               block_column: str | None = None, logit_trials: dict | None = None,
               fit_summary: bool = False) -> FitResult:
    """Fit every response in ``responses`` with the ``order`` polynomial of ``factors``; with
    ``block_column``, plus fixed block effects (sum-to-zero, results at the average block). ``order``:
    one order for every response, "suggested" (each response at its Fit Summary's suggestion) or
    {response: order} (see :func:`model_orders`).
    ``factors``: Factors (coded to [-1, +1] over their low-high in actual units, e.g. a design's
    ``factors`` or ``rsm.factors.read_sidecar(path)``) or column names, coded over the data's min
    and max. ``logit_trials`` (response -> trials column): fit that share's empirical logit instead
    and predict the share (rsm.fit.logit); ``rsm fit`` passes ``{"retention_rate": "n_picked"}`` for a
    population summary, which without it is fitted as a plain response. ``fit_summary``: also
    compare the standard orders on Design-Expert's Fit Summary (rsm.fit.summary), in ``summaries``."""
    from .data import as_factors
    factors = as_factors(df, factors)
    if not responses:
        raise RsmInputError("give at least one --response")
    if len(set(responses)) != len(responses):
        raise RsmInputError("a --response is given twice")
    clash = set(responses) & {f.name for f in factors}
    if clash:
        raise RsmInputError(f"{', '.join(sorted(clash))} is both a factor and a response")
    blocks = None
    if block_column is not None:
        from .data import require_columns
        if block_column in {f.name for f in factors} | set(responses):
            raise RsmInputError(f"--block {block_column!r} is also a factor or a response")
        require_columns(df, [block_column], "block column")
        if df[block_column].isna().any():
            raise RsmInputError(f"block column {block_column!r} has an empty cell in row "
                                f"{int(df[block_column].isna().to_numpy().argmax()) + 1}")
        blocks = df[block_column].to_numpy()
    from .data import design_arrays
    from .ols import backward_eliminate, fit_response

    orders = model_orders(order, responses)
    fit_summary = fit_summary or "suggested" in orders.values()
    fits, summaries = {}, {}
    logit_trials = logit_trials or {}
    for name in responses:
        x, y = design_arrays(df, factors, name)
        observed = (float(np.min(y)), float(np.max(y)))   # in the response's units, before any logit
        if name in logit_trials:
            from .data import numeric_column
            from .logit import empirical_logit
            n = numeric_column(df, logit_trials[name])
            if np.any(n < 1) or np.any((y < 0) | (y > 1)):
                raise RsmInputError(f"{name}: a share needs 0 <= {name} <= 1 and {logit_trials[name]} >= 1 in every row")
            y = empirical_logit(y, n)
        if fit_summary:   # on the scale fitted (the empirical logit of a share)
            from .summary import fit_summary as summarise
            summaries[name] = summarise(x, y, factors, name, blocks)
        if orders[name] == "suggested":
            orders[name] = summaries[name].suggested
            if orders[name] == "mean":
                raise RsmInputError(f"{name}: the fit summary suggests no factor terms (the mean: "
                                    f"{summaries[name].reason}); give its order, e.g. --model {name}=linear")
        terms = model_terms(len(factors), orders[name])
        fit = (backward_eliminate(x, y, factors, terms, name, alpha_out, blocks, block_column) if reduce
               else fit_response(x, y, factors, terms, name, blocks, block_column or "block"))
        scale = "logit" if name in logit_trials else fit.model.scale
        fit = dataclasses.replace(fit, model=dataclasses.replace(fit.model, scale=scale, observed_range=observed))
        fits[name] = fit
    common = set(orders.values())
    model_order = common.pop() if len(common) == 1 else ",".join(f"{r}={o}" for r, o in orders.items())
    return FitResult(tuple(factors), model_order, reduce, fits, data_path, block_column, summaries=summaries,
                     orders=orders if len(set(orders.values())) > 1 else {})
