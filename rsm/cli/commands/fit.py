"""rsm fit: OLS response-surface models with Design-Expert-style ANOVA."""
from __future__ import annotations

import sys

from ...errors import RsmInputError
from ...io import ensure_writable
from ...terms import MODEL_ORDERS
from ..argtypes import file_stem
from ..common import (add_data_options, add_force_option, add_json_option, add_report_dir_option, factor_names,
                      factor_ranges, json_path, json_to_stdout, provenance, response_names, write_json_output)

NAME = "fit"
HELP = "fit response-surface models (OLS, coded factors) and write ANOVA reports"
DESCRIPTION = ("Fit a polynomial model per response by ordinary least squares with the factors coded to "
               "[-1, +1] over their ranges (from --range, else the design's NAME.factors.json sidecar, else the "
               "data's min and max). Prints the ANOVA with Type III sums of squares, fit statistics, coefficients "
               "and equations; writes Markdown/CSV tables to --report-dir and a JSON that rsm optimise reads.")


def add_arguments(p):
    add_data_options(p, "CSV with factor and response columns", "response column (repeatable)",
                     "the design's sidecar, else the data's min and max")
    p.add_argument("--model", default="quadratic", type=model_option, metavar="ORDER",
                   help=f"polynomial order: {', '.join(MODEL_ORDERS)} (default quadratic); suggested: each response "
                        "at its fit summary's suggestion (implies --fit-summary); or per response, "
                        "e.g. force_N=quadratic,time_s=2fi (a response not named gets the quadratic)")
    p.add_argument("--reduce", action="store_true", help="backward elimination by p-value, keeping hierarchy")
    p.add_argument("--alpha-out", type=float, default=0.1, help="p-value above which --reduce drops a term (0.1)")
    p.add_argument("--block", metavar="COLUMN",
                   help="fixed block effects from this column (sum-to-zero; results at the average block)")
    p.add_argument("--path", choices=["steepest", "ascent", "descent"],
                   help="also report the path of steepest ascent (steepest = ascent) or descent: a line for a "
                        "first-order model, the ridge-analysis path with second-order terms")
    p.add_argument("--steps", type=int, default=10, help="points along --path after the centre (10)")
    p.add_argument("--step-size", type=float, default=0.5, help="coded distance between --path points (0.5)")
    p.add_argument("--path-design", metavar="CSV",
                   help="write the --path points after the centre as a design CSV for rsm run (the next runs of "
                        "sequential experimentation), with the fitted factor ranges as its sidecar; an existing "
                        "file is replaced only with --force")
    p.add_argument("--path-response", metavar="NAME",
                   help="the response whose path --path-design writes (needed when several are fitted)")
    p.add_argument("--fit-summary", action="store_true",
                   help="also compare the linear, 2FI, quadratic and cubic models as Design-Expert's Fit Summary "
                        "does (sequential sums of squares, lack of fit, R2 statistics) and say which order the data "
                        "support")
    p.add_argument("--compare", choices=["bao2024"], help="also write a comparison with a paper's printed tables")
    add_json_option(p, "the machine-readable fit (read by rsm optimise)")
    add_report_dir_option(p, "Markdown and CSV tables")
    add_force_option(p, "an existing --json file that an earlier rsm fit did not write")
    p.add_argument("--name", type=file_stem, default="fit",
                   help="file-name prefix of the tables in --report-dir (default fit)")
    p.add_argument("-q", "--quiet", action="store_true", help="do not print the tables")


def model_option(text: str):
    """--model: an order for every response, "suggested", or RESPONSE=ORDER,... (checked against
    the responses by rsm.fit.model_orders)."""
    import argparse
    text = text.strip()
    if "=" not in text:
        if text not in MODEL_ORDERS + ("suggested",):
            raise argparse.ArgumentTypeError(f"{text!r} is not one of {', '.join(MODEL_ORDERS)}, suggested, or "
                                             "RESPONSE=ORDER,...")
        return text
    orders = {}
    for item in text.split(","):
        name, sep, order = item.partition("=")
        name, order = name.strip(), order.strip()
        if not sep or not name or order not in MODEL_ORDERS + ("suggested",):
            raise argparse.ArgumentTypeError(f"{item.strip()!r} is not RESPONSE=ORDER with ORDER one of "
                                             f"{', '.join(MODEL_ORDERS)} or suggested")
        if name in orders:
            raise argparse.ArgumentTypeError(f"{name} is given twice")
        orders[name] = order
    return orders


def files(args):
    """Inputs and outputs, for ``check_distinct_files``: a path design keeps its sidecar beside it."""
    from ...factors import sidecar_path
    design = args.path_design
    return {"DATA": args.data}, {"--json": args.json, "--path-design": design,
                                 "the sidecar of --path-design": sidecar_path(design) if design else None}


def run(args) -> int:
    import pandas as pd

    from ...fit import fit_models  # heavy imports stay out of `rsm --help`
    from ...fit.data import finished_runs, read_csv, require_columns, resolve_factors

    # check every output path before any work, so a bad path leaves nothing behind
    json_path(args)
    if args.report_dir:
        ensure_writable(f"{args.report_dir}/{args.name}.md")
    _check_path_design_options(args)
    names = factor_names(args)
    args.response = response_names(args)
    if not 0 < args.alpha_out < 1:
        raise RsmInputError("--alpha-out must be between 0 and 1")
    df, left_out = finished_runs(read_csv(args.data))
    if df.empty:
        raise RsmInputError(f"{args.data} has no run with status ok")
    require_columns(df, names, "factor")
    require_columns(df, args.response, "response")
    ranges = factor_ranges(args)
    factors = resolve_factors(df, names, ranges, args.data)
    if args.block is not None:
        require_columns(df, [args.block], "block column")
    if args.path is not None and args.steps < 1:
        raise RsmInputError("--steps must be at least 1")
    from ...fit.logit import LOGIT_RESPONSES, TRIALS_COLUMN
    logit = {r: TRIALS_COLUMN for r in args.response if r in LOGIT_RESPONSES and TRIALS_COLUMN in df.columns}
    result = fit_models(df, factors, args.response, args.model, args.reduce, args.alpha_out, str(args.data),
                        block_column=args.block, logit_trials=logit, fit_summary=args.fit_summary)
    if args.path is not None:
        result.add_path("descent" if args.path == "descent" else "ascent", args.steps, args.step_size)
    design = None
    if args.path_design:
        from ...fit.path_design import path_design, path_response
        design = path_design(result, path_response(result, args.path_response))
    # notes are said once the fit stands, so that an error stays the only line on stderr
    for name in logit:
        print(f"rsm fit: {name} is a share of {TRIALS_COLUMN}: fitting its empirical logit "
              f"(ANOVA and coefficients on the logit scale; predictions are {name})", file=sys.stderr)
    if len(left_out):
        runs = ", ".join(str(r) for r in (left_out["run"] if "run" in left_out else left_out.index + 1))
        print(f"rsm fit: leaving out {len(left_out)} run(s) whose status is not ok: {runs}", file=sys.stderr)
    for name, summary in result.summaries.items():
        if summary.suggested == "mean":
            print(f"rsm fit: note: {name}: the fit summary finds no model order the data support ({summary.reason})",
                  file=sys.stderr)
        elif summary.suggested != result.order_of(name):
            print(f"rsm fit: note: {name}: the fit summary suggests --model {summary.suggested}, not the "
                  f"{result.order_of(name)} fitted ({summary.reason})", file=sys.stderr)
    for name, r in result.responses.items():
        pure = next((row for row in r.anova if row.source == "Pure Error"), None)
        if pure is not None and pure.sum_sq == 0:
            print(f"rsm fit: warning: {name}: the replicated runs have identical responses (pure error 0 on "
                  f"{pure.df} df, as a deterministic solver gives): the lack-of-fit F is infinite whatever the "
                  f"size of the lack of fit, and the residual counts those {pure.df} df without spread, so the "
                  f"terms' F tests and intervals are too optimistic; solve each point once", file=sys.stderr)
    result.extra.update({**provenance(args),
                         "left_out_runs": [{"run": _run_label(r.get("run"), i), "status": str(r.get("status")),
                                            "reason": str(r.get("reason", "") if pd.notna(r.get("reason", "")) else "")}
                                           for i, r in left_out.iterrows()]})
    comparison = None
    if args.compare:
        from ...fit.paper import compare_with_paper
        comparison = compare_with_paper(result, args.compare)
    if args.report_dir:
        from ...fit.tables import write_reports
        write_reports(result, args.report_dir, args.name)
        if comparison is not None:
            from ...fit.paper import write_comparison
            write_comparison(comparison, args.report_dir, f"{args.name}_vs_{args.compare}")
    if design is not None:
        design.write(args.path_design)
        result.extra["path_design"] = {"path": str(args.path_design), "response": design.info["response"],
                                       "direction": design.info["direction"], "runs": len(design.table)}
    if args.json:
        data = result.to_dict()
        if comparison is not None:
            data["paper_comparison"] = comparison.to_dict(orient="records")
        write_json_output(args, data)
    if not args.quiet and not json_to_stdout(args):
        from ...fit.tables import markdown_report
        print(markdown_report(result, f"Fit of {args.data}"))
    if design is not None:
        _say_path_design(args, design)
    return 0


def _check_path_design_options(args) -> None:
    """--path-design needs --path; --path-response needs --path-design; the file (and its sidecar)
    is replaced only with --force, as rsm design replaces a design."""
    from ..common import check_design_output

    if args.path_response is not None and not args.path_design:
        raise RsmInputError("--path-response chooses the path --path-design writes; give --path-design CSV")
    if not args.path_design:
        return
    if args.path is None:
        raise RsmInputError("--path-design writes the points of --path; give --path ascent or descent")
    check_design_output(args.path_design, args.force, "--path-design")


def _say_path_design(args, design) -> None:
    info, out = design.info, sys.stderr if json_to_stdout(args) else sys.stdout
    d = info["distances_coded"]
    line = (f"wrote {args.path_design} ({len(design.table)} runs along the path of steepest {info['direction']} of "
            f"{info['response']}, coded distances {d[0]:g} to {d[-1]:g} from the centre)")
    beyond = design.beyond_ranges()
    if beyond:   # the point of the path: it leaves the region the model was fitted on
        ranges = {f.name: f for f in design.factors}
        parts = []
        for k, (lo, hi) in beyond.items():
            f = ranges[k]
            side = f"up to {hi:.4g}" if hi > f.high else f"down to {lo:.4g}"
            parts.append(f"{k} {side} (fitted {f.low:g} to {f.high:g})")
        line += "; it leaves the fitted ranges, where the model is an extrapolation: " + ", ".join(parts)
    print(line, file=out)


def _run_label(value, index) -> int | str:
    """A left-out run's label: its ``run`` cell (a whole number, else the text), else its row number."""
    import math
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return int(index) + 1
    try:
        number = float(value)
    except (TypeError, ValueError):
        return str(value)
    return int(number) if math.isfinite(number) and number == int(number) else str(value)
