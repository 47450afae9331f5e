"""rsm diagnose: find the effect a response-surface model lacks, add it, report error before/after."""
from __future__ import annotations

import sys

from ... import __version__
from ...errors import RsmInputError
from ...io import ensure_writable, make_parent, read_json, write_text_atomic
from ...terms import MODEL_ORDERS
from ..argtypes import file_stem
from ..common import (add_data_options, add_force_option, add_json_option, add_report_dir_option, command_line,
                      factor_names, factor_ranges, json_path, json_to_stdout, response_names, warn_if_newer,
                      write_json_output)

NAME = "diagnose"
MAX_CV_REPEATS = 100  # each repeat reruns the whole selection in every fold: the work grows with it
HELP = "find the effect a response-surface model lacks, add it, and report the error before and after"
DESCRIPTION = (
    "Refit mode (no --model): fit the base polynomial to DATA and diagnose its lack of fit. Model mode "
    "(--model FIT.json): explain DATA minus the predictions of a model fitted elsewhere. Omnibus tests on the "
    "residuals (lack of fit, RESET, Breusch-Pagan, run-order autocorrelation), partial F tests of the candidates "
    "outside the factor space and one outlier test per run, Holm-adjusted as one family (outlying runs are left "
    "out of the search); then a candidate "
    "library fixed in advance (higher-order terms, every other numeric column as a covariate and text column as "
    "a block, but not the outputs and status columns of an rsm run table, run-order drift, Box-Cox transforms) is scored with Holm adjustment and aliasing checks; the best "
    "survivor is added and the search repeated, and an effect is accepted only if the same selection repeated in "
    "every cross-validation fold picks it in most folds and it lowers the cross-validated error "
    "(a transform's on the normalised Box-Cox scale; the errors printed are in the response's units).")


DEFAULT_CV_FOLDS = 10


def add_arguments(p):
    add_data_options(p, "CSV with factor, response and any other columns",
                     "response column (repeatable; the other responses are then excluded from the candidates)",
                     "the sidecar, else the data's min and max")
    p.add_argument("--model", metavar="FIT_JSON", help="model mode: a fit JSON written by 'rsm fit --json'")
    p.add_argument("--base", default="quadratic", choices=MODEL_ORDERS, help="base model in refit mode (quadratic)")
    p.add_argument("--order-column", metavar="COL", help="numeric run-order column (enables drift candidates)")
    p.add_argument("--covariate", action="append", default=[], metavar="COL",
                   help="test this column as a covariate even if it only numbers the rows (repeatable)")
    p.add_argument("--exclude", action="append", nargs="+", default=[], metavar="COL",
                   help="columns that are not candidates (repeatable)")
    p.add_argument("--alpha", type=float, default=0.05, help="family-wise level of the Holm-adjusted tests (0.05)")
    p.add_argument("--max-effects", type=int, default=2, help="at most this many effects added (2)")
    p.add_argument("--cv-folds", type=int, default=None,
                   help="folds of the cross-validation (default 10, or one per run when there are fewer)")
    p.add_argument("--cv-repeats", type=int, default=2, help="repeats of the cross-validation (2)")
    p.add_argument("--seed", type=int, default=0, help="seed of the cross-validation splits (0)")
    p.add_argument("--goal", action="append", default=[], metavar="NAME=GOAL:LOW:HIGH",
                   help="optional: also run rsm optimise with the base and the corrected models (as in rsm optimise)")
    p.add_argument("--bound", action="append", default=[], metavar="FACTOR=LOW:HIGH",
                   help="search bound for the optimum comparison (as in rsm optimise)")
    p.add_argument("--at", action="append", default=[], metavar="F1=V1,F2=V2,...",
                   help="also predict at this point with the base and corrected models (with --goal; repeatable)")
    add_json_option(p, "the machine-readable result")
    add_report_dir_option(p, "NAME.md and residual PNGs")
    add_force_option(p, "an existing --json file that an earlier rsm diagnose did not write")
    p.add_argument("--name", type=file_stem, default="diagnose", help="base name of the report files (diagnose)")


def files(args):
    """Inputs and outputs, for ``check_distinct_files``."""
    return {"DATA": args.data, "--model": args.model}, {"--json": args.json}


def run(args) -> int:
    from pathlib import Path

    import numpy as np

    from ...diagnose.core import build_diagnosis_problem, run as run_diagnosis
    from ...diagnose.report import json_document, markdown
    from ...diagnose.select import SelectConfig
    from ...fit.data import finished_runs, read_csv, require_columns, resolve_factors, run_numbers

    if not 0 < args.alpha < 1:
        raise RsmInputError("--alpha must be between 0 and 1")
    if args.max_effects < 1:
        raise RsmInputError("--max-effects must be at least 1")
    if (args.cv_folds is not None and args.cv_folds < 2) or args.cv_repeats < 1:
        raise RsmInputError("--cv-folds must be at least 2 and --cv-repeats at least 1")
    if args.cv_repeats > MAX_CV_REPEATS:
        raise RsmInputError(f"--cv-repeats {args.cv_repeats} is more than {MAX_CV_REPEATS}")
    if args.seed < 0:
        raise RsmInputError(f"--seed must not be negative, got {args.seed}")
    names = factor_names(args)
    responses = response_names(args)
    exclude = [c for group in args.exclude for c in group]
    json_path(args)
    report_dir = Path(args.report_dir) if args.report_dir else None
    if report_dir is not None:
        ensure_writable(report_dir / f"{args.name}.md")
    raw = read_csv(args.data)
    df, left_out = finished_runs(raw)   # results of rsm run: only ok runs have responses
    if df.empty:
        raise RsmInputError(f"{args.data} has no run with status ok")
    labels = run_numbers(raw)
    ok = raw["status"].astype(str).to_numpy() == "ok" if len(left_out) else None
    run_labels = None if ok is None else labels[ok]   # (None: the runs are 1..n in the reports)
    require_columns(df, names, "factor")
    require_columns(df, responses, "response")
    if args.order_column:
        require_columns(df, [args.order_column], "order column")
    require_columns(df, exclude, "excluded column")
    factors = resolve_factors(df, names, factor_ranges(args), args.data)
    models = None
    if args.model:
        from ...fit.model import load_models
        models = load_models(args.model)
        warn_if_newer(read_json(args.model, "fit file"), args.model, "diagnose")
        missing = [r for r in responses if r not in models]
        if missing:
            raise RsmInputError(f"the fit file has no model for {', '.join(missing)} (it has {', '.join(models)})")
        factors = list(next(iter(models.values())).factors)
    if args.cv_folds is None:   # the default: 10-fold, leave-one-out on a design of fewer runs
        args.cv_folds = min(DEFAULT_CV_FOLDS, len(df))
    skip = set(names) | set(responses) | set(exclude) | ({args.order_column} if args.order_column else set())
    _check_data(df, factors, responses, args.cv_folds, None if models else args.base,
                [c for c in df.columns if c not in skip])
    cfg = SelectConfig(alpha=args.alpha, max_effects=args.max_effects, cv_folds=args.cv_folds,
                       cv_repeats=args.cv_repeats, seed=args.seed)
    goals, bounds = _goals(args, responses, names)
    from ...runs.design import computed_columns
    from ...runs.solvers import DEFAULT_SOLVER, solver_io
    # an rsm run table's other outputs and status columns are outcomes, not candidates
    outputs = computed_columns(df.columns, solver_io(DEFAULT_SOLVER).output_names)
    diags, corrected, problems = [], {}, {}
    for r in responses:
        others = [o for o in responses if o != r]
        prob = build_diagnosis_problem(df, factors, r, base=args.base, model=models[r] if models else None,
                             order_column=args.order_column, exclude=exclude + others, covariates=args.covariate,
                             outputs=outputs)
        if run_labels is not None:
            from dataclasses import replace
            prob = replace(prob, run_labels=run_labels)
        try:
            d, c = run_diagnosis(prob, cfg)
        except np.linalg.LinAlgError as exc:  # a last fence: the checks above should leave none
            raise RsmInputError(f"{r}: the diagnosis met a singular least-squares problem on this data ({exc}); "
                                f"try fewer --cv-folds or more runs") from None
        diags.append(d)
        corrected[r] = c
        problems[r] = prob
    optimum = None
    if goals:
        if models is not None:
            raise RsmInputError("--goal (the optimum comparison) needs refit mode, without --model")
        from ...diagnose.optimum import compare_optimum
        from ...optimise import parse_point
        at = [parse_point(spec, names) for spec in args.at]
        optimum = compare_optimum(corrected, factors, goals, bounds, seed=args.seed, at=at)
    command = command_line(args)
    plots = {}
    if report_dir is not None:
        from ...diagnose.plots import plot_residuals
        x = df[names].to_numpy(dtype=float)
        for d in diags:
            plots[d.response] = _write(lambda path, _: plot_residuals(problems[d.response], d, x, path),
                                       report_dir / f"{args.name}_{d.response}_residuals.png", None)
        _write(write_text_atomic, report_dir / f"{args.name}.md",
               markdown(diags, str(args.data), command, plots, optimum))
    inputs = {"data_path": str(args.data), "data_path_absolute": str(Path(args.data).resolve()),
              "factors": [f.to_dict() for f in factors], "base": None if models else args.base,
              "model": args.model, "order_column": args.order_column, "exclude": exclude, "responses": responses}
    doc = json_document(diags, command, __version__, optimum, plots, inputs)
    if len(left_out):
        doc["left_out_runs"] = [{"run": int(r), "status": str(st)} for r, st in
                                zip(labels[~ok], left_out["status"])]
        print(f"rsm diagnose: leaving out {len(left_out)} run(s) whose status is not ok: "
              f"{', '.join(str(int(r)) for r in labels[~ok])}", file=sys.stderr)
    write_json_output(args, doc)
    if not json_to_stdout(args):
        _print(diags, optimum)
    return 0


def _check_data(df, factors, responses, cv_folds, base, candidates) -> None:
    """The input checks rsm fit makes, before any diagnosis: finite factor values near their coding
    range, a design that can estimate the base model (refit mode), responses that vary and can be
    squared, numeric candidate columns that can be squared, no more folds than runs, and training
    folds large enough to fit the base model and test a candidate."""
    import numpy as np
    import pandas as pd

    from ...fit.data import MAX_RESPONSE_MAGNITUDE

    from ...diagnose.core import MIN_TEST_DF
    from ...fit.data import check_coded, check_response, numeric_column
    from ...terms import model_matrix, model_terms

    columns = []
    for f in factors:
        x = numeric_column(df, f.name)
        check_coded(f, x)
        columns.append(f.code(x))
    if base is not None:
        X = model_matrix(np.column_stack(columns), model_terms(len(factors), base))
        # (too few runs for the base model is build_diagnosis_problem's message, so that one comes first)
        if X.shape[0] - X.shape[1] >= MIN_TEST_DF and np.linalg.matrix_rank(X) < X.shape[1]:
            raise RsmInputError(f"the design cannot estimate every term of the {base} base model (aliased "
                                f"terms); choose a smaller --base")
    for r in responses:
        check_response(numeric_column(df, r), r)
    if cv_folds > len(df):
        raise RsmInputError(f"--cv-folds {cv_folds} is more than the {len(df)} runs; use at most {len(df)} "
                            f"(leave-one-out)")
    n = len(df)
    needed = (len(model_terms(len(factors), base)) + 1 if base is not None else 0) + MIN_TEST_DF
    smallest_training = n - -(-n // cv_folds)  # a fold holds at most ceil(n / folds) runs out
    if n >= needed and smallest_training < needed:  # (n < needed: build_diagnosis_problem's "too few runs" says it)
        if cv_folds == n:   # leave-one-out already: more folds cannot help
            raise RsmInputError(f"leave-one-out cross-validation of the {n} runs keeps {smallest_training} in each "
                                f"training fold; testing a candidate needs {needed}: add runs (or a smaller --base)")
        raise RsmInputError(f"with --cv-folds {cv_folds} a training fold keeps {smallest_training} of the {n} runs; "
                            f"testing a candidate needs {needed} (use more folds or more runs)")
    for col in candidates:
        values = df[col]
        if pd.api.types.is_numeric_dtype(values):
            with np.errstate(all="ignore"):
                big = float(np.nanmax(np.abs(values.to_numpy(dtype=float)))) if values.notna().any() else 0.0
            if not big <= MAX_RESPONSE_MAGNITUDE:
                raise RsmInputError(f"column {col!r} reaches {big:.3g}, too large to square in floating point as a "
                                    f"candidate covariate; rescale it or --exclude it")


def _write(writer, path, payload):
    """Write through ``writer``; an OS failure is one line, not a traceback."""
    try:
        return writer(make_parent(path), payload)
    except OSError as exc:
        raise RsmInputError(f"cannot write {path}: {exc.strerror or exc}") from None


def _goals(args, responses, names):
    if not args.goal:
        if args.bound or args.at:
            raise RsmInputError("--bound and --at are only used with --goal")
        return [], []
    from ...optimise import GoalSpec, parse_bound, parse_goal
    goals = []
    for spec in args.goal:
        name, kind, lo, hi, target = parse_goal(spec)
        if name not in responses and name not in names:
            raise RsmInputError(f"goal {name!r} names neither a --response nor a factor")
        goals.append(GoalSpec(name, kind, lo, hi, target))
    return goals, [parse_bound(b) for b in args.bound]


def _g(value) -> str:
    """An error as printed: four digits, or 'undefined' (PRESS when a run has leverage 1, say) for NaN."""
    import math
    return f"{value:.4g}" if value is not None and math.isfinite(value) else "undefined"


def _print(diags, optimum):
    from ...diagnose.report import TRANSFORM_NOTE, transform_added
    out = sys.stdout
    for d in diags:
        eb, ea = d.error_before, d.error_after
        print(f"{d.response}: {d.conclusion}", file=out)
        print(f"  error before: RMSE {_g(eb.rmse)}, CV RMSE {_g(eb.cv_rmse)}, PRESS {_g(eb.press)}", file=out)
        print(f"  error after:  RMSE {_g(ea.rmse)}, CV RMSE {_g(ea.cv_rmse)}, PRESS {_g(ea.press)}", file=out)
        if transform_added(d):
            print(f"  ({TRANSFORM_NOTE})", file=out)
    if optimum is not None:
        for label, o in (("base", optimum.base), ("corrected", optimum.corrected)):
            fac = ", ".join(f"{k}={v:.4g}" for k, v in o["factors"].items())
            pr = ", ".join(f"{k}={v:.4g}" for k, v in o["predicted"].items())
            print(f"optimum ({label} models): {fac}; predicted {pr}; D={o['desirability']:.3f}", file=out)
