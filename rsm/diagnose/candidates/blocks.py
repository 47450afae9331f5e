"""Text columns of the data: each is a candidate block factor (one indicator per level after the
first, levels sorted so the coding does not depend on row order). A column the runs computed
(``LibraryContext.outputs``: an rsm run table's status or outcome) is skipped."""
from __future__ import annotations

import numpy as np

from ._base import Candidate, LibraryContext, output_skip_reason
from .covariates import _is_numeric

KIND = "block"
ORDER = 30  # its place in the library (kinds by ORDER, then name)
OUTSIDE_FACTOR_SPACE = True  # a column of the data: tested in the detection gate


def enumerate_candidates(ctx: LibraryContext) -> list[Candidate]:
    out = []
    for name, values in ctx.extra_columns.items():
        if _is_numeric(values):
            continue
        v = np.asarray(values, dtype=object)
        key, label = f"block:{name}", name
        if output_skip_reason(ctx, name):   # the runs' status or outcome: an outcome, not a block
            out.append(Candidate(KIND, label, key, column=name, skip_reason=output_skip_reason(ctx, name)))
            continue
        missing = np.array([x is None or (isinstance(x, float) and x != x) or str(x).strip() == "" for x in v])
        if missing.any():
            out.append(Candidate(KIND, label, key, column=name, skip_reason="has empty cells"))
            continue
        s = np.array([str(x) for x in v])
        levels = sorted(set(s))
        if len(levels) < 2:
            out.append(Candidate(KIND, label, key, column=name, skip_reason="has a single level"))
            continue
        if len(levels) > len(s) // 2:
            out.append(Candidate(KIND, label, key, column=name,
                                 skip_reason=f"has {len(levels)} levels in {len(s)} runs (an identifier, not a block)"))
            continue
        cols = np.column_stack([(s == lev).astype(float) for lev in levels[1:]])
        names = tuple(f"{name}[{lev}]" for lev in levels[1:])
        out.append(Candidate(KIND, label, key, columns=cols, column_names=names, column=name))
    return out
