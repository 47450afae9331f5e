"""The runs to make next when ``rsm diagnose`` stopped on an ambiguous group: read the diagnosis
and its data back into arrays, and choose new runs that tell the group's candidate terms apart
(``rsm.designs.discriminate``: T-optimal, maximin over pairs of candidates)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import RsmInputError
from ..factors import Factor, factors_from_dicts
from ..terms import MODEL_ORDERS, Term, model_terms, term_from_dict


@dataclass(frozen=True, eq=False)
class AmbiguityProblem:
    """One ambiguous group of one response, with the data it was found on (factors coded)."""

    response: str
    factors: tuple[Factor, ...]
    x_coded: np.ndarray
    y: np.ndarray
    base_order: str
    candidate_terms: tuple[Term, ...]
    candidate_labels: tuple[str, ...]
    data_path: str
    next_run_label: int

    @property
    def base_terms(self) -> list[Term]:
        return model_terms(len(self.factors), self.base_order)


def _response_doc(doc: dict, response: str | None) -> tuple[str, dict]:
    if "responses" in doc and isinstance(doc["responses"], dict):
        per = doc["responses"]
        if response is None:
            if len(per) > 1:
                raise RsmInputError(f"the diagnosis has several responses ({', '.join(per)}); choose one with --response")
            response = next(iter(per))
        if response not in per:
            raise RsmInputError(f"the diagnosis has no response {response!r} (it has {', '.join(per)})")
        return response, per[response]
    name = doc.get("response")
    if name is None:
        raise RsmInputError("this JSON is not a diagnosis written by 'rsm diagnose --json' (no response)")
    if response is not None and response != name:
        raise RsmInputError(f"the diagnosis is of {name!r}, not {response!r}")
    return name, doc


def locate_data(doc: dict, diagnosis_path: str | Path) -> Path:
    """The data file the diagnosis was made on: as recorded, else absolute, else beside the diagnosis."""
    inputs = doc.get("inputs") or {}
    recorded = inputs.get("data_path")
    if not recorded:
        raise RsmInputError("the diagnosis does not record its data (written by an older rsm diagnose); "
                            "rerun rsm diagnose --json, or pass --data")
    for cand in (Path(recorded), Path(inputs.get("data_path_absolute") or recorded),
                 Path(diagnosis_path).parent / Path(recorded).name):
        if cand.exists():
            return cand
    raise RsmInputError(f"the diagnosis's data file {recorded} is not found; pass --data")


def ambiguity_problem(doc: dict, data, data_path: str, response: str | None = None,
                      group: int = 1) -> AmbiguityProblem:
    """The ``group``-th (1-based) ambiguous group of ``response`` in the diagnosis ``doc``, on ``data``."""
    from .core import _numeric

    inputs = doc.get("inputs")
    if not inputs or "factors" not in inputs:
        raise RsmInputError("the diagnosis does not record its factors and ranges (written by an older rsm diagnose); "
                            "rerun rsm diagnose --json")
    name, body = _response_doc(doc, response)
    if body.get("mode") == "model" or not inputs.get("base"):
        raise RsmInputError("rsm augment needs a refit-mode diagnosis (one without --model): it refits the base "
                            "model with each candidate")
    base = inputs["base"]
    if base not in MODEL_ORDERS:
        raise RsmInputError(f"the diagnosis's base model {base!r} is not one of {', '.join(MODEL_ORDERS)}")
    groups = body.get("ambiguous") or []
    if not groups:
        raise RsmInputError(f"the diagnosis of {name} has no ambiguous group: there is nothing to tell apart")
    if not 1 <= group <= len(groups):
        raise RsmInputError(f"--group {group}: the diagnosis of {name} has {len(groups)} ambiguous group(s)")
    members = groups[group - 1]
    factors = factors_from_dicts(inputs["factors"])
    names = [f.name for f in factors]
    not_terms = [m.get("label", "?") for m in members if m.get("kind") != "term" or not m.get("term")]
    if not_terms:
        raise RsmInputError(f"the ambiguous group holds {', '.join(not_terms)}, which new factor settings cannot "
                            "separate: rsm augment chooses runs only for polynomial-term candidates")
    if len(members) < 2:
        raise RsmInputError(f"the ambiguous group of {name} has one candidate ({members[0].get('label')}, flagged for "
                            "its VIF): there is no rival to tell it apart from")
    terms = tuple(term_from_dict(m["term"], names) for m in members)
    for col in names + [name]:
        if col not in data.columns:
            raise RsmInputError(f"column {col!r} of the diagnosis is not in {data_path}")
    x = np.column_stack([_numeric(data[n], f"factor {n}") for n in names])
    y = _numeric(data[name], f"response {name}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise RsmInputError(f"{data_path} has empty or non-finite factor or response cells")
    x_coded = np.column_stack([f.code(x[:, j]) for j, f in enumerate(factors)])
    label = len(y) + 1
    if "run" in data.columns:
        import pandas as pd
        runs = pd.to_numeric(data["run"], errors="coerce")
        if runs.notna().all():
            label = int(runs.max()) + 1
    return AmbiguityProblem(name, tuple(factors), x_coded, y, base, terms, tuple(m.get("label", "") for m in members),
                            str(data_path), label)


def choose_runs(problem: AmbiguityProblem, n_new: int, constraints=(), levels: int | None = None,
                starts: int = 5, seed: int = 0):
    """T-optimal new runs inside the factor ranges (and constraints) for the problem's group."""
    from ..designs.discriminate import discriminating_runs
    from ..designs.optimal import candidate_grid

    if n_new < 1:
        raise RsmInputError("--runs must be at least 1")
    if starts < 1:
        raise RsmInputError("--starts must be at least 1")
    k = len(problem.factors)
    grid = candidate_grid(k, levels or (5 if k <= 4 else 3), constraints, problem.factors)
    return discriminating_runs(problem.x_coded, problem.y, problem.base_terms, list(problem.candidate_terms), n_new,
                               grid, starts=starts, seed=seed)
