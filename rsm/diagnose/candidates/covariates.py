"""Numeric columns of the data that are not factors, the response, the run order or excluded:
each is a candidate covariate, entered linearly in its own units. A column the runs computed
(``LibraryContext.outputs``: another response of an rsm run results table) is skipped unless listed
with ``--covariate``.

A column that only numbers the rows (strictly increasing integers) is skipped unless the user
lists it with ``--covariate``: it carries run order only if the rows are in run order, which the
data cannot say, so it is a run-order candidate when declared with ``--order-column`` and
otherwise an identifier. Tested silently as a covariate it is a drift candidate in disguise that
competes with (and, correlated with sequential blocks, hides) the effects it stands in for."""
from __future__ import annotations

import numpy as np

from ._base import Candidate, LibraryContext, output_skip_reason

KIND = "covariate"
ORDER = 20  # its place in the library (kinds by ORDER, then name)
OUTSIDE_FACTOR_SPACE = True  # a column of the data: tested in the detection gate


def enumerate_candidates(ctx: LibraryContext) -> list[Candidate]:
    out = []
    for name, values in ctx.extra_columns.items():
        if not _is_numeric(values):
            continue
        v = np.asarray(values, dtype=float)
        label = name
        computed = output_skip_reason(ctx, name, "; --covariate NAME tests it anyway")
        if computed:
            out.append(Candidate(KIND, label, f"covariate:{name}", column=name, skip_reason=computed))
            continue
        if not np.all(np.isfinite(v)):
            out.append(Candidate(KIND, label, f"covariate:{name}", column=name,
                                 skip_reason="has missing or non-finite values"))
            continue
        if np.ptp(v) == 0:
            out.append(Candidate(KIND, label, f"covariate:{name}", column=name, skip_reason="is constant"))
            continue
        if name not in ctx.covariates and numbers_the_rows(v):
            out.append(Candidate(KIND, label, f"covariate:{name}", column=name,
                                 skip_reason="only numbers the rows (strictly increasing integers): a run-order "
                                             "candidate with --order-column, a covariate with --covariate"))
            continue
        col = v[:, None]  # raw units; the model's intercept absorbs the level
        out.append(Candidate(KIND, label, f"covariate:{name}", columns=col, column_names=(name,), column=name))
    return out


def numbers_the_rows(v: np.ndarray) -> bool:
    """True for strictly increasing integers (a row number or run index, whatever its name)."""
    v = np.asarray(v, dtype=float)
    return len(v) >= 3 and bool(np.all(v == np.round(v)) and np.all(np.diff(v) > 0))


def _is_numeric(values) -> bool:
    return np.asarray(values).dtype.kind in "biuf"
