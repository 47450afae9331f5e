"""Higher-order polynomial terms in the factors: every term of the full cubic model (three-factor
interactions, A²B-type terms, cubes) that the base model lacks; in model mode also the intercept
and the lower-order terms, since an external model can miss those too."""
from __future__ import annotations

import numpy as np

from ...terms import intercept, model_matrix, model_terms, term_label
from ._base import Candidate, LibraryContext

KIND = "term"
ORDER = 10  # its place in the library (kinds by ORDER, then name)


def enumerate_candidates(ctx: LibraryContext) -> list[Candidate]:
    n = len(ctx.factor_names)
    pool = model_terms(n, "cubic")
    if ctx.model_mode:
        pool = [intercept(n)] + pool
    out = []
    for term in pool:
        if term in ctx.base_terms:
            continue
        label = term_label(term, list(ctx.factor_names))
        col = model_matrix(ctx.x_coded, [term], with_intercept=False) if any(term) else np.ones((len(ctx.x_coded), 1))
        out.append(Candidate(KIND, label, f"term:{label}", columns=col, column_names=(label,), term=term))
    return out
