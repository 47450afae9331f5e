"""rsm confirm: confirmation runs against the fitted model's prediction interval."""
from __future__ import annotations

import sys

from ...errors import RsmInputError
from ..common import (add_force_option, add_json_option, add_output_option, check_overwrite, json_path,
                      json_to_stdout, provenance, say, starts_with, warn_if_newer, write_json_output)

NAME = "confirm"
HELP = "compare confirmation runs with the fitted model's prediction interval for their mean"
DESCRIPTION = (
    "Compare what was measured at chosen settings (confirmation runs, e.g. at the optimum rsm optimise found) "
    "with what the fit (rsm fit --json) predicts there: the observed mean of n runs against the prediction "
    "interval for the mean of n new runs, yhat +- t * sqrt(se_mean^2 + sigma^2 / n), as Design-Expert's "
    "Confirmation does. Give the runs as a CSV (--data: the factor columns and any fitted response columns, one "
    "row per run, or with an n column a row's means of n runs; rows at the same settings are one point, and a "
    "status column other than ok leaves a row out), "
    "or one point's means (--at F1=V1,... --observed Y=MEAN --n N). A mean outside the interval says the model "
    "does not hold there; inside, it is confirmed to within its own noise. Exit status 0 either way.")

MARK = "# rsm confirm"


def add_arguments(p):
    p.add_argument("fit_json", metavar="FIT_JSON", help="fit written by rsm fit --json")
    p.add_argument("--data", metavar="CSV", help="confirmation runs: factor columns and response columns")
    p.add_argument("--at", metavar="F1=V1,F2=V2,...", help="the settings of one point (with --observed)")
    p.add_argument("--observed", action="append", default=[], metavar="RESPONSE=MEAN",
                   help="the observed mean of a response at --at (repeatable)")
    p.add_argument("--n", type=int, default=1, help="how many runs each --observed mean is of (default 1)")
    p.add_argument("--alpha", type=float, default=0.05, help="1 - the interval's level (default 0.05: 95%%)")
    add_output_option(p, "write a Markdown report here", metavar="MD")
    add_json_option(p, "the machine-readable comparison")
    add_force_option(p, "an existing Markdown file that an earlier rsm confirm did not write")


def files(args):
    return {"FIT_JSON": args.fit_json, "--data": args.data}, {"-o": args.output, "--json": args.json}


def run(args) -> int:
    from ...fit.confirm import confirm
    from ...fit.model import load_models
    from ...io import read_json, write_text_atomic

    json_path(args)
    if args.output:
        check_overwrite(args.output, args.force, starts_with(MARK), "a report rsm confirm wrote")
    if not 0 < args.alpha < 1:
        raise RsmInputError("--alpha must be between 0 and 1")
    if args.n < 1:
        raise RsmInputError("--n must be at least 1")
    if bool(args.data) == bool(args.at):
        raise RsmInputError("give the confirmation runs as --data CSV, or one point as --at ... --observed ...")
    if args.at and not args.observed:
        raise RsmInputError("--at needs the means measured there: --observed RESPONSE=MEAN")
    if args.data and (args.observed or args.n != 1):
        raise RsmInputError("--observed and --n go with --at; --data gives each run's values")
    models = load_models(args.fit_json)
    warn_if_newer(read_json(args.fit_json, "fit file"), args.fit_json, "confirm")
    factor_names = next(iter(models.values())).factor_names
    observations = (_from_data(args.data, factor_names, list(models)) if args.data
                    else [_from_point(args, factor_names)])
    result = confirm(models, observations, args.alpha)
    write_json_output(args, {**result.to_dict(), "fit_json": str(args.fit_json), **provenance(args)})
    text = _markdown(result, args)
    if args.output:
        write_text_atomic(args.output, text)
    if not json_to_stdout(args):
        print(text, end="")
    if args.output:
        say(args, f"wrote {args.output}")
    outside = [r for r in result.rows if not r.inside_ranges]
    if outside:
        print(f"rsm confirm: note: {len(outside)} comparison(s) at settings outside the fitted ranges: the "
              "prediction there is an extrapolation", file=sys.stderr)
    return 0


def _from_point(args, factor_names):
    from ...optimise.goals import parse_number, parse_point
    point = parse_point(args.at, factor_names)
    observed = {}
    for spec in args.observed:
        name, sep, value = spec.partition("=")
        if not sep or not name.strip():
            raise RsmInputError(f"--observed {spec!r} must be RESPONSE=MEAN, e.g. force_N=8.92")
        if name.strip() in observed:
            raise RsmInputError(f"--observed {name.strip()} is given twice")
        observed[name.strip()] = (parse_number(value, f"--observed {name.strip()}"), args.n)
    return point, observed


def _from_data(path, factor_names, responses):
    """(point, {response: values or (mean, n)}) for each distinct setting of the CSV's rows. A row is
    one run; with an ``n`` column it is the mean of n runs (a published mean), and the rows of a
    setting are then pooled as the mean of all their runs. An empty response cell is not a run."""
    import numpy as np

    from ...fit.data import finished_runs, numeric_column, read_csv, require_columns

    df, _ = finished_runs(read_csv(path))
    if df.empty:
        raise RsmInputError(f"{path} has no run with status ok")
    require_columns(df, factor_names, "factor")
    present = [r for r in responses if r in df.columns]
    if not present:
        raise RsmInputError(f"{path} has none of the fit's responses ({', '.join(responses)}) as a column")
    from ...factors import check_magnitude
    x = np.column_stack([numeric_column(df, f) for f in factor_names])
    for j, f in enumerate(factor_names):   # as --at is checked: no factor range reaches there
        check_magnitude(f"{path}: column {f!r}", *x[:, j], hint="no factor's range can reach there")
    counts = None
    if "n" in df.columns:
        counts = numeric_column(df, "n")
        if not np.all((counts >= 1) & (counts == np.round(counts))):
            raise RsmInputError(f"{path}: column n (the runs a row's values are the mean of) must hold whole "
                                "numbers >= 1")
    values = {r: _response_values(df, r, path) for r in present}
    keys = [tuple(np.round(row, 9)) for row in x]
    out = []
    for key in dict.fromkeys(keys):   # points in the order the file first has them
        rows = np.array([i for i, k in enumerate(keys) if k == key])
        point = dict(zip(factor_names, (float(v) for v in x[rows[0]])))
        observed = {}
        for r in present:
            have = rows[np.isfinite(values[r][rows])]
            if not len(have):
                continue
            if counts is None:
                observed[r] = values[r][have]
            else:
                n = counts[have]
                observed[r] = (float(np.sum(n * values[r][have]) / np.sum(n)), int(np.sum(n)))
        if observed:
            out.append((point, observed))
    return out


def _response_values(df, name, path):
    """A response column as floats, an empty cell as NaN (not measured); text or an infinity is refused."""
    import numpy as np
    import pandas as pd

    values = pd.to_numeric(df[name], errors="coerce").to_numpy(float)
    bad = (df[name].notna().to_numpy() & ~np.isfinite(values))
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise RsmInputError(f"{path}: column {name!r} row {row + 1}: {df[name].iloc[row]!r} is not a number "
                            "(leave the cell empty where it was not measured)")
    return values


def _markdown(result, args) -> str:
    from ...format import markdown_table, number, p_value
    level = f"{100 * (1 - result.alpha):g}%"
    rows = []
    for r in result.rows:
        rows.append([", ".join(f"{k} {number(v)}" for k, v in r.point.items()), r.response, str(r.n),
                     number(r.observed_mean) + (f" (sd {number(r.observed_sd)})" if r.observed_sd is not None else ""),
                     number(r.predicted), f"{number(r.pi_low)} … {number(r.pi_high)}",
                     f"{100 * r.difference / abs(r.predicted):+.1f}%" if r.predicted else number(r.difference),
                     p_value(r.p), "yes" if r.confirmed else "**no**"])
    heads = ["point", "response", "n", "observed mean", "predicted", f"{level} PI for the mean of n", "difference",
             "p", "confirmed"]
    confirmed = sum(r.confirmed for r in result.rows)
    return (f"{MARK} {args.fit_json}\n\n"
            f"Confirmation runs against the fit: the observed mean of n runs and the {level} prediction interval "
            "for the mean of n new runs at the same settings (yhat ± t·sqrt(se_mean² + σ²/n)); p is the two-sided "
            "test of the difference.\n\n" + markdown_table(rows, heads) + "\n\n"
            f"{confirmed} of {len(result.rows)} confirmed.\n")
