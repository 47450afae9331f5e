"""Design-Expert's Fit Summary: which polynomial order the data support.

Before the ANOVA of one model, Design-Expert compares the standard orders (linear, two-factor
interaction, quadratic, cubic) on three tables, and suggests one:

- **Sequential model sums of squares** (Type I): each order's terms added to the next lower
  order's (with blocks, entered first), ``SS = RSS(lower) - RSS(higher)`` on the rank it adds,
  tested against the higher order's own residual mean square.
- **Lack of fit** of each order against the pure error of the replicated points (replicates in
  different blocks kept apart, as the ANOVA does).
- **Model statistics** of each order: standard deviation, R², adjusted and predicted R², PRESS
  (with blocks, over the total after the blocks, as the ANOVA's statistics).

An order is **aliased** when the design cannot estimate all its terms (the cubic on a CCD or a
Box-Behnken, or any model with no residual df left); its row shows the rank it adds but no test.
The **suggestion** is Design-Expert's rule: the highest order that is not aliased and whose added
terms are significant (sequential p below ``alpha``); "mean" when not even the linear terms are.
It is a suggestion: a significant lack of fit of the suggested order is said beside it.

The sums of squares are those of R's ``anova()`` of a ``rsm(y ~ Block + SO(x1, x2))`` fit
(``tests/test_fit_summary.py`` checks them on ChemReact), whose F tests use the full model's
residual instead: the last row's F and p agree, the lower orders' do not by design.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from ..errors import RsmInputError
from ..terms import MODEL_ORDERS, model_matrix, model_terms
from .lack_of_fit import lack_of_fit
from .ols import LEVERAGE_ONE_TOL, block_columns, block_levels

ORDER_LABELS = {"linear": "Linear", "2fi": "2FI", "quadratic": "Quadratic", "cubic": "Cubic"}
ALPHA = 0.05


@dataclass(frozen=True)
class SequentialRow:
    """One row of the sequential table: ``source`` ("Linear vs Mean", ...), its sum of squares on
    ``df`` (the rank it adds), and F and p against the larger model's residual (None when aliased)."""

    source: str
    sum_sq: float
    df: int
    mean_sq: float | None
    F: float | None
    p: float | None
    aliased: bool = False


@dataclass(frozen=True)
class OrderStatistics:
    """One order's lack of fit and statistics; ``aliased`` orders have neither (None)."""

    order: str
    aliased: bool
    residual_ss: float
    residual_df: int
    lack_of_fit_ss: float | None
    lack_of_fit_df: int | None
    lack_of_fit_F: float | None
    lack_of_fit_p: float | None
    std_dev: float | None
    r2: float | None
    adj_r2: float | None
    pred_r2: float | None
    press: float | None


@dataclass(frozen=True)
class FitSummary:
    """Design-Expert's Fit Summary of one response (see the module docstring)."""

    response: str
    sequential: tuple[SequentialRow, ...]
    orders: tuple[OrderStatistics, ...]
    pure_error_ss: float | None
    pure_error_df: int | None
    suggested: str                  # an order of MODEL_ORDERS, or "mean"
    reason: str
    alpha: float = ALPHA

    TABLES = ("sequential", "lack_of_fit", "statistics")

    def to_frame(self, table: str = "sequential"):
        """``sequential``, ``lack_of_fit`` (one row per order, then the pure error) or ``statistics``."""
        import pandas as pd

        mark = {o.order: ("suggested" if o.order == self.suggested else "aliased" if o.aliased else "")
                for o in self.orders}
        if table == "sequential":
            return pd.DataFrame([{"source": r.source, "sum_sq": r.sum_sq, "df": r.df, "mean_sq": r.mean_sq, "F": r.F,
                                  "p": r.p, "note": "aliased" if r.aliased else
                                  ("suggested" if r.source.split(" vs ")[0] == ORDER_LABELS.get(self.suggested) else "")}
                                 for r in self.sequential])
        if table == "lack_of_fit":
            rows = [{"source": ORDER_LABELS[o.order], "sum_sq": o.lack_of_fit_ss, "df": o.lack_of_fit_df,
                     "mean_sq": _ratio(o.lack_of_fit_ss, o.lack_of_fit_df), "F": o.lack_of_fit_F,
                     "p": o.lack_of_fit_p, "note": mark[o.order]} for o in self.orders]
            rows.append({"source": "Pure Error", "sum_sq": self.pure_error_ss, "df": self.pure_error_df,
                         "mean_sq": _ratio(self.pure_error_ss, self.pure_error_df), "F": None, "p": None, "note": ""})
            return pd.DataFrame(rows)
        if table == "statistics":
            return pd.DataFrame([{"source": ORDER_LABELS[o.order], "std_dev": o.std_dev, "r2": o.r2, "adj_r2": o.adj_r2,
                                  "pred_r2": o.pred_r2, "press": o.press, "note": mark[o.order]} for o in self.orders])
        raise ValueError(f"table must be one of {', '.join(self.TABLES)}, not {table!r}")

    def to_dict(self) -> dict:
        """The JSON form (``rsm fit --fit-summary --json``: each response's ``fit_summary``)."""
        from dataclasses import asdict

        from ..format import finite

        def clean(row: dict) -> dict:
            return {k: finite(v) if isinstance(v, float) else v for k, v in row.items()}
        return {"suggested": self.suggested, "reason": self.reason, "alpha": self.alpha,
                "pure_error_ss": finite(self.pure_error_ss), "pure_error_df": self.pure_error_df,
                "sequential": [clean(asdict(r)) for r in self.sequential],
                "orders": [clean(asdict(o)) for o in self.orders]}

    @classmethod
    def from_dict(cls, response: str, d: dict) -> "FitSummary":
        return cls(response, tuple(SequentialRow(**r) for r in d["sequential"]),
                   tuple(OrderStatistics(**o) for o in d["orders"]), d.get("pure_error_ss"), d.get("pure_error_df"),
                   str(d["suggested"]), str(d["reason"]), float(d.get("alpha", ALPHA)))


def _ratio(a, b):
    return None if a is None or not b else a / b


def _project(X: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, int, np.ndarray]:
    """Residuals of the least-squares projection of ``y`` on ``X``'s columns, its rank, and the
    leverages (for PRESS); rank-revealing, so an aliased model gives what it can estimate."""
    U, s, _ = np.linalg.svd(X, full_matrices=False)
    rank = int(np.sum(s > s[0] * max(X.shape) * np.finfo(float).eps)) if len(s) else 0
    Q = U[:, :rank]
    return y - Q @ (Q.T @ y), rank, np.einsum("ij,ij->i", Q, Q)


def fit_summary(x_actual: np.ndarray, y: np.ndarray, factors, response: str = "y", blocks=None,
                alpha: float = ALPHA) -> FitSummary:
    """The Fit Summary of ``y`` over the coded ``factors`` (each order with the intercept and, given
    ``blocks``, sum-to-zero block effects)."""
    y = np.asarray(y, dtype=float)
    n = len(y)
    coded = np.column_stack([f.code(np.asarray(x_actual, float)[:, j]) for j, f in enumerate(factors)])
    base = [np.ones((n, 1))]
    points = coded
    if blocks is not None:
        levels = block_levels(blocks)
        if len(levels) < 2:
            raise RsmInputError(f"{response}: the block column has a single level; drop --block")
        base.append(block_columns(blocks, levels))
        points = np.column_stack([coded, [levels.index(str(b)) for b in blocks]])
    B = np.hstack(base)
    ss_total_corrected = float(np.sum((y - y.mean()) ** 2))
    resid_base, rank_base, _ = _project(B, y)
    rss_base = float(resid_base @ resid_base)
    ss_after_blocks = rss_base   # the total the statistics are taken over (Cor Total minus the blocks)

    fits = {}
    for order in MODEL_ORDERS:
        X = np.hstack([model_matrix(coded, model_terms(len(factors), order)), B[:, 1:]])   # (its own intercept)
        resid, rank, h = _project(X, y)
        aliased = rank < X.shape[1] or n - rank < 1
        fits[order] = (float(resid @ resid), rank, h, aliased, resid)

    sequential = [SequentialRow("Mean vs Total", float(n * y.mean() ** 2), 1, float(n * y.mean() ** 2), None, None)]
    previous = "Mean"
    if blocks is not None:
        ss_block = ss_total_corrected - rss_base
        sequential.append(SequentialRow("Block vs Mean", ss_block, rank_base - 1, ss_block / (rank_base - 1), None, None))
        previous = "Block"
    prev_rss, prev_rank = rss_base, rank_base
    for order in MODEL_ORDERS:
        rss, rank, _, aliased, _ = fits[order]
        df = rank - prev_rank
        ss = max(prev_rss - rss, 0.0) if df > 0 else 0.0   # no rank added: the difference is round-off
        label = f"{ORDER_LABELS[order]} vs {previous}"
        if aliased or df < 1:
            sequential.append(SequentialRow(label, ss, df, ss / df if df else None, None, None, True))
        else:
            mse = rss / (n - rank)
            F = (ss / df) / mse if mse > 0 else np.inf
            sequential.append(SequentialRow(label, ss, df, ss / df, float(F), float(stats.f.sf(F, df, n - rank))))
        previous, prev_rss, prev_rank = ORDER_LABELS[order], rss, rank
    last = max((o for o in MODEL_ORDERS if not fits[o][3]), key=MODEL_ORDERS.index, default=None)
    if last is not None:
        rss, rank = fits[last][0], fits[last][1]
        sequential.append(SequentialRow("Residual", rss, n - rank, rss / (n - rank), None, None))
    sequential.append(SequentialRow("Total", float(np.sum(y ** 2)), n, float(np.sum(y ** 2)) / n, None, None))

    pure = lack_of_fit(points, y, fits["linear"][0], fits["linear"][1])
    orders = []
    for order in MODEL_ORDERS:
        rss, rank, h, aliased, resid = fits[order]
        if aliased:
            orders.append(OrderStatistics(order, True, rss, n - rank, *([None] * 9)))
            continue
        df_res = n - rank
        lof = lack_of_fit(points, y, rss, rank)
        mse = rss / df_res
        press = float(np.sum((resid / (1 - h)) ** 2)) if np.all(h < 1 - LEVERAGE_ONE_TOL) else None
        r2 = 1 - rss / ss_after_blocks if ss_after_blocks > 0 else None
        adj = (1 - mse / (ss_after_blocks / (n - rank_base)) if ss_after_blocks > 0 and n > rank_base else None)
        pred = 1 - press / ss_after_blocks if press is not None and ss_after_blocks > 0 else None
        orders.append(OrderStatistics(order, False, rss, df_res,
                                      lof.ss_lof if lof else None, lof.df_lof if lof else None,
                                      float(lof.f) if lof else None, float(lof.p) if lof else None,
                                      float(np.sqrt(mse)), r2, adj, pred, press))
    suggested, reason = _suggest(sequential, orders, alpha, blocks is not None)
    return FitSummary(response, tuple(sequential), tuple(orders), pure.ss_pe if pure else None,
                      pure.df_pe if pure else None, suggested, reason, alpha)


def _suggest(sequential, orders, alpha, blocked) -> tuple[str, str]:
    """Design-Expert's rule: the highest order not aliased whose added terms are significant."""
    by_order = {o.order: o for o in orders}
    rows = {r.source.split(" vs ")[0]: r for r in sequential}
    significant = [o for o in MODEL_ORDERS if not by_order[o].aliased
                   and rows[ORDER_LABELS[o]].p is not None and rows[ORDER_LABELS[o]].p < alpha]
    aliased = [ORDER_LABELS[o] for o in MODEL_ORDERS if by_order[o].aliased]
    tail = f"; {', '.join(aliased)} {'is' if len(aliased) == 1 else 'are'} aliased on this design" if aliased else ""
    if not significant:
        return "mean", (f"No order's added terms are significant at {alpha:g}: the factors explain nothing the "
                        f"noise does not (the {'block' if blocked else 'mean'} model){tail}")
    best = max(significant, key=MODEL_ORDERS.index)
    row = rows[ORDER_LABELS[best]]
    why = (f"{ORDER_LABELS[best]}: the highest order whose added terms are significant ({row.source}, "
           f"{_p(row.p)}) and that is not aliased{tail}")
    lof = by_order[best]
    if lof.lack_of_fit_p is not None and lof.lack_of_fit_p < alpha:
        why += f"; its lack of fit is significant ({_p(lof.lack_of_fit_p)}): a transform or other terms may be needed"
    return best, why


def _p(p: float) -> str:
    """'p = 0.0123' or 'p < 0.0001'."""
    from ..format import p_value
    text = p_value(p)
    return f"p {text}" if text.startswith("<") else f"p = {text}"
