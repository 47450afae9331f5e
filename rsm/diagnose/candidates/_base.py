"""What a candidate effect is, and what the library builders are given to enumerate them (a helper
of the kind modules, not a kind: its name starts with ``_``, so the registry does not list it)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LibraryContext:
    """The data-independent facts the library is built from (the response is never read here,
    so the library is fixed before looking at it; only its positivity decides whether Box-Cox applies)."""

    factor_names: tuple[str, ...]
    x_coded: np.ndarray                      # (n_runs, n_factors), factors coded to [-1, +1]
    base_terms: tuple[tuple[int, ...], ...]  # terms of the base model (intercept excluded)
    model_mode: bool                         # residual of an external model is being explained
    extra_columns: dict                      # name -> 1-D array (numeric or text) of unmodelled columns
    order_column: str | None = None
    order: np.ndarray | None = None          # numeric run order, same length as the data
    response_positive: bool = True
    covariates: tuple[str, ...] = ()         # columns the user listed with --covariate (always candidates)
    outputs: tuple[str, ...] = ()            # columns the runs computed (rsm run's outputs): not candidates


# Why a column the runs computed is no candidate: it is measured with the response, after the runs'
# settings took effect, so "explaining" the response by it conditions on an outcome (a time that
# grows with the force "explains" the force) instead of finding what the model lacks.
OUTPUT_NOTE = "is computed by the runs (an output, measured with the response): not a candidate"


def output_skip_reason(ctx: LibraryContext, name: str, hint: str = "") -> str | None:
    """OUTPUT_NOTE (and ``hint``) for a column the runs computed that the user did not list with
    --covariate; None for any other column."""
    return OUTPUT_NOTE + hint if name in ctx.outputs and name not in ctx.covariates else None


@dataclass(frozen=True, eq=False)
class Candidate:
    """One candidate effect. ``columns`` (n_runs, k) are added to the model; a transform has no
    columns and changes the response instead. ``skip_reason`` set means it cannot be estimated."""

    kind: str
    label: str
    key: str
    columns: np.ndarray | None = None
    column_names: tuple[str, ...] = ()
    term: tuple[int, ...] | None = None
    column: str | None = None
    transform: str | None = None
    lam: float | None = None
    skip_reason: str | None = None

    @property
    def k(self) -> int:
        return 0 if self.columns is None else self.columns.shape[1]
