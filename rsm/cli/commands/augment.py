"""rsm augment: the next runs that tell apart the candidates of an ambiguous diagnosis."""
from __future__ import annotations

import sys
from pathlib import Path

from ...errors import RsmInputError
from ...io import read_json, write_text_atomic
from ..common import (add_force_option, add_json_option, add_output_option, check_overwrite, json_path, provenance,
                      say, warn_if_newer, write_json_output)

NAME = "augment"
HELP = "choose the next runs that tell apart the candidates of an ambiguous rsm diagnose result"
DESCRIPTION = (
    "Read a diagnosis (rsm diagnose --json) that stopped on an ambiguous group of candidate terms, refit the base "
    "model with each candidate on the diagnosis's data to estimate its size and the noise, and choose --runs new "
    "runs inside the factor ranges (and any --constraint) that maximise the smallest non-centrality of the F test "
    "between two candidates (T-optimality on what of one candidate the base model plus the other cannot fit, "
    "maximin over ordered pairs). Writes the new runs, in actual units, as a design CSV with its factor sidecar, "
    "and reports the expected separation (non-centrality and power) before and after. The base model is the one the "
    "group is ambiguous in: the diagnosis's base order plus the terms, block, run-order drift or transform it added "
    "before it stopped, on the runs it used; when it added a block, the new runs form a block of their own (written "
    "in that column; label: --new-block, else the next number or 'augment').")


def add_arguments(p):
    p.add_argument("diagnosis", help="diagnosis JSON written by rsm diagnose --json")
    p.add_argument("--runs", type=int, required=True, help="number of new runs (K >= 1)")
    add_output_option(p, "CSV of the new runs to write", required=True)
    p.add_argument("--data", help="data the diagnosis was made on (default: the path it records)")
    p.add_argument("--response", help="response to augment for (needed when the diagnosis has several)")
    p.add_argument("--group", type=int, default=1, help="which ambiguous group (1-based, default 1)")
    p.add_argument("--constraint", action="append", default=[], metavar="EXPR",
                   help="linear constraint on the factors in actual units (as in rsm optimise; repeatable)")
    p.add_argument("--candidate-levels", type=int, metavar="L",
                   help="grid levels per factor of the candidate runs (5 up to 4 factors, else 3)")
    p.add_argument("--starts", type=int, default=5, help="seeded random starts of the exchange (5)")
    p.add_argument("--seed", type=int, default=0, help="seed of the starts (0)")
    p.add_argument("--new-block", metavar="LABEL",
                   help="the new runs' block label; without a block effect in the diagnosis, the new runs are "
                        "then given an intercept of their own too (made on another day), in a column 'block'")
    add_force_option(p)
    add_json_option(p)


def files(args):
    """Inputs and outputs, for ``check_distinct_files``: the new runs keep a factor sidecar beside them."""
    from ...factors import sidecar_path
    return ({"DIAGNOSIS": args.diagnosis, "--data": args.data},
            {"-o": args.output, "the sidecar of -o": sidecar_path(args.output), "--json": args.json})


def run(args) -> int:
    from ...diagnose.next_runs import ambiguity_problem, choose_runs, locate_data
    from ...diagnose.schema import check_diagnosis_document
    from ...factors import is_sidecar, sidecar_path, write_sidecar
    from ...fit.data import read_csv

    if args.runs < 1:
        raise RsmInputError("--runs must be at least 1")
    if args.seed < 0:
        raise RsmInputError(f"--seed must not be negative, got {args.seed}")
    out = check_overwrite(args.output, args.force)
    check_overwrite(sidecar_path(out), args.force, is_sidecar, "a factor sidecar rsm wrote")
    json_path(args)
    path = Path(args.diagnosis)
    doc = read_json(path, "diagnosis")  # a folder, a missing file, not UTF-8, bad or too deep JSON: one line
    check_diagnosis_document(doc, str(path))  # a hand-edited group, term or factor list: one line naming it
    warn_if_newer(doc, path, "augment")
    data_path = Path(args.data) if args.data else locate_data(doc, path)
    if data_path.resolve() == out.resolve():
        raise RsmInputError("-o must differ from the data file: existing runs are never overwritten")
    problem = ambiguity_problem(doc, read_csv(data_path), str(data_path), args.response, args.group, args.new_block)
    constraints = []
    if args.constraint:
        from ...constraints import parse_constraint
        for text in args.constraint:
            constraints += parse_constraint(text, [f.name for f in problem.factors])
    result = choose_runs(problem, args.runs, constraints, args.candidate_levels, args.starts, args.seed)
    import pandas as pd

    table = pd.DataFrame({"run": range(problem.next_run_label, problem.next_run_label + args.runs)})
    for j, f in enumerate(problem.factors):
        table[f.name] = f.decode(result.new_coded[:, j])
    if problem.order_column and problem.order_column not in table.columns:
        table[problem.order_column] = problem.new_order(args.runs)
    if problem.new_block is not None:
        table[problem.block_column] = [problem.new_block] * args.runs
    write_text_atomic(out, table.to_csv(index=False, float_format="%.10g"))
    write_sidecar(out, list(problem.factors))
    labels = problem.candidate_labels
    summary = {
        "path": str(out), "response": problem.response, "data_path": problem.data_path,
        "existing_runs": int(len(problem.y)), "new_runs": int(args.runs), "base": problem.base_order,
        "base_added": list(problem.carried), "base_extra_columns": list(problem.extra_names),
        "transform": problem.transform, "left_out_runs": list(problem.left_out_runs),
        "new_block": problem.new_block, "block_column": problem.block_column,
        "candidates": [{"label": lab, "size_coded": float(s), "sigma": float(sd)}
                       for lab, s, sd in zip(labels, result.sizes, result.sigma)],
        "criterion": "T (maximin over ordered pairs of the non-centrality of the 1-df F test of the true candidate "
                     "against the base model plus the rival, at the sizes estimated on the existing runs)",
        "min_noncentrality_before": result.criterion_before, "min_noncentrality_after": result.criterion_after,
        "pairs": [{"true": labels[p.true_index], "rival": labels[p.rival_index], "noncentrality_before": p.lambda_before,
                   "noncentrality_after": p.lambda_after, "power_after": p.power_after, "df_resid": p.df_resid_after}
                  for p in result.pairs],
        "max_correlation_before": _max_off(result.correlation_before),
        "max_correlation_after": _max_off(result.correlation_after),
        "runs": table.to_dict(orient="records"), **provenance(args)}
    write_json_output(args, summary)
    say(args, f"wrote {out}: {args.runs} new run(s) for {problem.response} to tell apart {' / '.join(labels)}")
    if problem.carried:
        say(args, f"  base model: {problem.base_order} + {', '.join(problem.carried)} (added by the diagnosis)")
    if problem.new_block is not None:
        say(args, f"  the new runs are block {problem.new_block} of column {problem.block_column}, with an intercept "
                  "of their own")
    if problem.left_out_runs:
        say(args, f"  run(s) {', '.join(map(str, problem.left_out_runs))} left out, as the diagnosis left them out")
    for p in summary["pairs"]:
        say(args, f"  if {p['true']} is true, against {p['rival']}: non-centrality {p['noncentrality_before']:.3g} -> "
                  f"{p['noncentrality_after']:.3g} (power {p['power_after']:.2f} at {ALPHA})")
    say(args, f"  largest correlation between candidates after the base model: "
              f"{summary['max_correlation_before']:.3f} -> {summary['max_correlation_after']:.3f}")
    _warn_if_inseparable(result.pairs, labels)
    return 0


ALPHA = 0.05          # the level of the F test whose power is reported (discriminating_runs' default)


def _warn_if_inseparable(pairs, labels) -> None:
    """A warning on stderr when the best runs found leave a pair at power alpha (non-centrality 0, up to
    round-off): on a coarse --candidate-levels grid every run can lie where two candidates coincide, and
    the runs written then separate nothing although the command succeeds."""
    import math
    stuck = [p for p in pairs if math.isfinite(p.power_after) and p.power_after <= ALPHA + 1e-6]
    if not stuck:
        return
    p = stuck[0]
    print(f"rsm augment: warning: the best runs found cannot separate {len(stuck)} of {len(pairs)} candidate pair(s) "
          f"(e.g. {labels[p.true_index]} against {labels[p.rival_index]}: power {p.power_after:.2f}, no more than "
          f"the {ALPHA} level): the runs were written (exit 0) but will not tell these apart; try more --runs or "
          "--candidate-levels", file=sys.stderr)


def _max_off(c):
    import numpy as np
    m = c.copy()
    np.fill_diagonal(m, np.nan)
    return float(np.nanmax(m)) if np.isfinite(m).any() else float("nan")
