"""D- and I-optimal designs (rsm.designs.optimal: Fedorov exchange from seeded random starts and
from pydoe's modified-Fedorov design) over a candidate grid of the factor box, optionally cut by
linear ``--constraint``s in actual units (the parser of ``rsm optimise``).

``--augment DATA.csv`` keeps the runs of an existing design (its factor columns, verbatim and in
their order) and adds ``--runs`` new ones chosen for ``--model`` given them (D-optimal
augmentation: the existing runs are fixed rows of the information matrix). When the existing
design has a ``block`` column, its labels are kept and the new runs form a new block (they are run
later, on another day or batch): the runs are then chosen for the blocked model, every block with
its own intercept. ``--new-block LABEL`` names that block (default: the next number, or
``augment`` for text labels) and, for a design without blocks, labels the existing runs block 1
and the new ones LABEL.
"""
import numpy as np

from ...errors import RsmInputError
from ...terms import MODEL_ORDERS, model_terms
from .. import pydoe_backend
from ..block_labels import block_label, new_block_label
from ..generated import Generated
from ..optimal import candidate_grid, candidate_levels, check_exchange_effort, optimal_design

NAME = "optimal"
HELP = ("D- or I-optimal: --criterion D|I --runs N --model MODEL over the factor box (--constraint, "
        "--candidate-levels); --augment DATA.csv adds --runs to an existing design, never moving it")
DEGREE = {"linear": 1, "quadratic": 2, "cubic": 3}  # models pydoe's optimal_design can build itself


def add_arguments(group):
    group.add_argument("--runs", type=int, help="optimal: number of (new) runs")
    group.add_argument("--model", choices=MODEL_ORDERS, help="optimal: the model the design is for (quadratic)")
    group.add_argument("--constraint", action="append", default=[], metavar="EXPR",
                       help="optimal: linear constraint on the factors in actual units, e.g. 'a + 2*b <= 10' "
                            "(repeatable; the syntax of rsm optimise --constraint)")
    group.add_argument("--candidate-levels", type=int, metavar="L",
                       help="optimal: grid levels per factor of the candidate set (5 up to 4 factors, else 3)")
    group.add_argument("--augment", metavar="DATA_CSV",
                       help="optimal: keep the runs of this design (its factor columns) and add --runs to them")
    group.add_argument("--new-block", metavar="LABEL",
                       help="optimal, with --augment: the block label of the new runs (default: the next block "
                            "number when the existing design has a block column; an unblocked design becomes block 1)")
    group.add_argument("--starts", type=int, default=10, help="optimal: seeded random starts of the exchange (10)")


def default_factors(options):
    """With --augment and no --factor, the factors (and ranges) of the existing design's sidecar."""
    if not options.augment:
        return []
    from ...factors import read_sidecar
    found = read_sidecar(options.augment)
    if found is None:
        raise RsmInputError(f"{options.augment} has no factor sidecar; give its factors with --factor NAME:LOW:HIGH")
    return found


def _existing_runs(path, factors):
    import pandas as pd

    from ...io import read_csv_table
    df = read_csv_table(path, "--augment")  # a folder, repeated columns, no rows: one line, as for every input
    missing = [f.name for f in factors if f.name not in df.columns]
    if missing:
        raise RsmInputError(f"--augment {path} has no column {missing[0]!r}")
    if df.empty:
        raise RsmInputError(f"--augment {path} has no runs")
    actual = df[[f.name for f in factors]].apply(pd.to_numeric, errors="coerce").to_numpy(dtype=float)
    if not np.all(np.isfinite(actual)):
        raise RsmInputError(f"--augment {path}: a factor cell is empty or not a number")
    labels = tuple(_run_label(v) for v in df["run"]) if "run" in df.columns else ()
    blocks = None
    if "block" in df.columns:
        if df["block"].isna().any():
            raise RsmInputError(f"--augment {path}: a block cell is empty")
        blocks = tuple(block_label(v) for v in df["block"])
    return actual, labels, blocks


def _run_label(value):
    """A run label as written: a whole number as an int (``3.0`` read from a CSV is run 3), else as is."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        return value
    return int(number) if number.is_integer() else value


def generate(factors, options):
    k = len(factors)
    criterion = options.criterion or "D"
    if criterion not in ("D", "I"):
        raise RsmInputError(f"--criterion {criterion} is for --type lhs; an optimal design takes D or I")
    if options.runs is None:
        raise RsmInputError("--type optimal needs --runs N")
    check_exchange_effort(options.runs, options.starts)
    order = options.model or "quadratic"
    terms = model_terms(k, order)
    constraints = []
    if options.constraint:
        # the same parser as rsm optimise, so a region is written the same way everywhere
        from ...constraints import parse_constraint
        for text in options.constraint:
            constraints += parse_constraint(text, [f.name for f in factors])
    levels = candidate_levels(k, options.candidate_levels)
    cands = candidate_grid(k, levels, constraints, factors)
    fixed_actual, labels, fixed, fixed_blocks, block_labels = None, (), None, None, ()
    if options.new_block is not None and not options.augment:
        raise RsmInputError("--new-block applies to --augment (the block of the runs added to an existing design)")
    if options.augment:
        fixed_actual, labels, fixed_blocks = _existing_runs(options.augment, factors)
        fixed = np.column_stack([f.code(fixed_actual[:, j]) for j, f in enumerate(factors)])
        if fixed_blocks is None and options.new_block is not None:
            fixed_blocks = (1,) * len(fixed_actual)
        if fixed_blocks is not None:
            new_label = new_block_label(set(fixed_blocks), options.new_block)
            block_labels = fixed_blocks + (new_label,) * options.runs
    extra = []
    if fixed is None and order in DEGREE and len(cands) <= 2000:
        try:
            extra.append(pydoe_backend.optimal_from_candidates(cands, options.runs, DEGREE[order], criterion))
        except (ValueError, np.linalg.LinAlgError):
            pass  # pydoe's start is one start among several; the seeded ones remain
    result = optimal_design(cands, terms, options.runs, criterion, fixed, starts=options.starts,
                            seed=options.seed or 0, extra_starts=extra, fixed_blocks=fixed_blocks)
    info = {"criterion": criterion, "model": order, "candidates": int(len(cands)), "candidate_levels": levels,
            "d_efficiency_percent": result.d_efficiency_percent, "log_det_information": result.log_det,
            "average_prediction_variance": result.average_variance, "starts": result.starts,
            "existing_runs": int(result.n_fixed), "new_runs": int(options.runs),
            "constraints": [c.text for c in constraints]}
    if block_labels:
        info["new_block"] = block_labels[-1]
        info["blocks"] = len(set(block_labels))
    new = result.coded[result.n_fixed:]
    if fixed is None:
        return Generated(new, info=info)
    return Generated(np.vstack([fixed, new]), fixed_actual=fixed_actual, fixed_labels=labels, info=info,
                     block_labels=block_labels)
