"""The runs to make next when ``rsm diagnose`` stopped on an ambiguous group: read the diagnosis
and its data back into arrays, and choose new runs that tell the group's candidate terms apart
(``rsm.designs.discriminate``: T-optimal, maximin over pairs of candidates).

The base model is the one the group is ambiguous *in*: the diagnosis's base order plus what it added
before it stopped (terms; a block, whose existing levels keep their intercepts while the new runs
form a block of their own; a run-order drift, continued over the new runs in the order written; a
response transform), on the runs it used (outlying runs it left out stay out). A covariate it added
is refused: its values at runs not yet made are unknown. ``--new-block`` without an added block
still gives the new runs an intercept of their own (made on another day)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import RsmInputError
from ..factors import Factor, factors_from_dicts
from ..terms import MODEL_ORDERS, Term, model_terms, term_from_dict
from .candidates.run_order import drift_centre, drift_column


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
    added_terms: tuple[Term, ...] = ()
    extra_old: np.ndarray | None = None      # (n, e) block / drift columns at the existing runs
    extra_names: tuple[str, ...] = ()
    block_column: str | None = None          # the new runs' block: its column in the CSV ...
    new_block: object = None                 # ... and label (None: the new runs are in no block) ...
    block_width: int = 0                     # ... and its columns in extra_old (old levels after the first, new)
    order_column: str | None = None          # a run-order drift in the model: its column ...
    order_drifts: tuple[str, ...] = ()       # ... "linear" / "quadratic" ...
    order_last: float = 0.0                  # ... the last existing position ...
    order_mid: float = 0.0                   # ... and the centre of the quadratic drift
    transform: str | None = None             # Box-Cox name the response was transformed by
    left_out_runs: tuple = ()                # the diagnosis's outlying runs, left out here too
    carried: tuple[str, ...] = ()            # labels of the diagnosis's added effects in the base

    @property
    def base_terms(self) -> list[Term]:
        return model_terms(len(self.factors), self.base_order) + list(self.added_terms)

    def new_order(self, n_new: int) -> np.ndarray:
        """The new runs' places in the run order: after the existing ones, in the order written."""
        return self.order_last + np.arange(1, n_new + 1, dtype=float)

    def extra_new(self, n_new: int) -> np.ndarray | None:
        """(n_new, e) block / drift columns at the new runs, matching ``extra_old``."""
        if self.extra_old is None:
            return None
        cols = []
        if self.new_block is not None:
            cols += [np.zeros(n_new)] * (self.block_width - 1) + [np.ones(n_new)]
        t = self.new_order(n_new)
        cols += [drift_column(t, kind, self.order_mid) for kind in self.order_drifts]
        return np.column_stack(cols)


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
                      group: int = 1, new_block=None) -> AmbiguityProblem:
    """The ``group``-th (1-based) ambiguous group of ``response`` in the diagnosis ``doc``, on ``data``
    (rsm run's results: only ``ok`` runs, as the diagnosis used); ``new_block``: the new runs'
    block label (None: the next one when the diagnosis added a block, else no block)."""
    from ..fit.data import finished_runs, run_numbers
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
    label = len(data) + 1
    if "run" in data.columns:
        import pandas as pd
        runs = pd.to_numeric(data["run"], errors="coerce")
        if runs.notna().all():
            label = int(runs.max()) + 1
    raw = data
    data, not_ok = finished_runs(raw)                 # as rsm diagnose: runs that did not finish are out
    labels = run_numbers(raw)[raw["status"].astype(str).to_numpy() == "ok"] if len(not_ok) else \
        np.arange(1, len(data) + 1)
    finished = data
    keep = np.ones(len(data), bool)
    try:
        searched_without = int(body.get("n_runs_used", len(data))) < int(body.get("n_runs", len(data)))
        outlying = [o.get("run") for o in body.get("outliers") or []]
    except (TypeError, ValueError, AttributeError):
        raise RsmInputError("the diagnosis's n_runs, n_runs_used or outliers are malformed") from None
    if searched_without:
        for run in outlying:                          # the diagnosis searched without them
            keep &= labels != run
    data = data[keep].reset_index(drop=True)
    left_out = tuple(int(v) for v in labels[~keep])
    x = np.column_stack([_numeric(data[n], f"factor {n}") for n in names])
    y = _numeric(data[name], f"response {name}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise RsmInputError(f"{data_path} has empty or non-finite factor or response cells")
    x_coded = np.column_stack([f.code(x[:, j]) for j, f in enumerate(factors)])
    carried = _carried(body.get("effects") or [], data, names, y, raw, finished, new_block)
    return AmbiguityProblem(name, tuple(factors), x_coded, carried.pop("y"), base, terms,
                            tuple(m.get("label", "") for m in members), str(data_path), label,
                            left_out_runs=left_out, **carried)


def _carried(effects: list, data, names: list, y: np.ndarray, raw, finished, new_block) -> dict:
    """The diagnosis's added effects as AmbiguityProblem fields: terms, block and drift columns, transform
    (``data``: the runs used; ``finished``: before the outliers were left out; ``raw``: every row)."""
    from ..designs.block_labels import block_label, new_block_label
    from .candidates.transforms import POWERS, forward

    out = {"added_terms": [], "carried": [], "y": y}
    extra, extra_names = [], []
    block_column, drifts = None, []
    for e in effects:
        if not isinstance(e, dict):
            raise RsmInputError("the diagnosis's effects are malformed (each must be an object)")
        kind, lab = e.get("kind"), e.get("label", "?")
        if kind == "term" and e.get("term"):
            out["added_terms"].append(term_from_dict(e["term"], names))
        elif kind == "block" and e.get("column") in data.columns:
            block_column = e["column"]
        elif kind == "run_order" and e.get("column") in data.columns:
            drifts.append("quadratic" if "quadratic" in lab else "linear")
            out["order_column"] = e["column"]
        elif kind == "transform" and e.get("transform") in POWERS:
            if not np.all(y > 0):
                raise RsmInputError(f"the diagnosis transformed the response ({lab}), but it has values <= 0 here")
            out["y"] = forward(y, POWERS[e["transform"]])
            out["transform"] = e["transform"]
        elif kind == "covariate":
            raise RsmInputError(f"the diagnosis added covariate {lab}: its values at runs not yet made are unknown, "
                                "so rsm augment cannot choose runs with it in the model")
        else:
            raise RsmInputError(f"the diagnosis added {lab} ({kind}), which rsm augment cannot carry into the new runs "
                                "(its column is not in the data?)")
        out["carried"].append(lab)
    if block_column is not None or new_block is not None:
        column = block_column or "block"
        levels = sorted({str(v) for v in data[block_column]}) if block_column else []
        existing = {block_label(v) for v in raw[column]} if column in raw.columns else set()
        label = new_block_label(existing, new_block, holder="the data")
        for lev in levels[1:]:
            extra.append((data[block_column].astype(str).to_numpy() == lev).astype(float))
            extra_names.append(f"{column}[{lev}]")
        extra.append(np.zeros(len(data)))                 # the new runs' own block
        extra_names.append(f"{column}[{label}]")
        out.update(block_column=column, new_block=label, block_width=len(extra))
    if drifts:
        col = out["order_column"]
        t_done = _numeric_column(finished, col)        # the diagnosis centred the drift on these
        t = _numeric_column(data, col)
        out.update(order_drifts=tuple(drifts), order_last=float(np.max(_numeric_column(raw, col))),
                   order_mid=drift_centre(t_done))
        for d in drifts:
            extra.append(drift_column(t, d, out["order_mid"]))
            extra_names.append(f"{col} ({d} drift)")
    out["added_terms"] = tuple(out["added_terms"])
    out["carried"] = tuple(out["carried"])
    if extra:
        out.update(extra_old=np.column_stack(extra), extra_names=tuple(extra_names))
    return out


def _numeric_column(df, col: str) -> np.ndarray:
    import pandas as pd
    v = pd.to_numeric(df[col], errors="coerce").to_numpy(dtype=float)
    if not np.all(np.isfinite(v)):
        raise RsmInputError(f"order column {col!r} has empty or non-numeric cells")
    return v


def choose_runs(problem: AmbiguityProblem, n_new: int, constraints=(), levels: int | None = None,
                starts: int = 5, seed: int = 0):
    """T-optimal new runs inside the factor ranges (and constraints) for the problem's group."""
    from ..designs.discriminate import discriminating_runs
    from ..designs.optimal import candidate_grid, candidate_levels, check_exchange_effort

    check_exchange_effort(n_new, starts)
    k = len(problem.factors)
    grid = candidate_grid(k, candidate_levels(k, levels), constraints, problem.factors)
    return discriminating_runs(problem.x_coded, problem.y, problem.base_terms, list(problem.candidate_terms), n_new,
                               grid, starts=starts, seed=seed, extra_old=problem.extra_old,
                               extra_new=problem.extra_new(n_new))
