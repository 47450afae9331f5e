"""``rsm validate``: the solver's validation table against the paper's data."""
from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from ...errors import RsmInputError
from ...io import write_json_atomic, write_text_atomic
from ..argtypes import number, whole
from ..common import (ProgressBar, add_force_option, add_json_option, add_output_option, check_overwrite, json_path,
                      provenance, say, starts_with, write_json_output, written_by)

NAME = "validate"
HELP = "validate the FE solver against the paper's measurements and simulations"
DESCRIPTION = """\
Solve the validation cases (pure pull at 0 and 90 deg, pull-only and twist-only force-angle
curves, the paper's 36 Table 6 runs, the viscosity/azimuth sensitivity, and the verification:
analytic checks, energy balance, mesh and step convergence) and write the
table as JSON (-o), Markdown and CSV beside it (same stem), and the force-angle curves as PNG
files in the same folder. --runs takes the Table 6 results from an `rsm run` results CSV
instead of solving them again. Exit status 0 when the table was written (whether or not
every target passes: the table says which miss), 2 for bad input. An existing -o that is an
earlier validation table is replaced; any other file needs --force."""


# a finer step than 0.1 deg resolves nothing the curves show and asks for thousands of solves
_step = number(lambda v: 0.1 <= v <= 90, "be between 0.1 and 90")
_limit = whole(0, "not be negative")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from solver.interface import FIDELITIES

    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    add_output_option(parser, "JSON output (default reports/solver_validation.json); .md, .csv and PNGs go beside it",
                      default="reports/solver_validation.json", metavar="PATH.json")
    parser.add_argument("--fidelity", choices=FIDELITIES, default="default", help="solver fidelity")
    parser.add_argument("--runs", metavar="RESULTS.csv", help="Table 6 results from `rsm run` (not solved again)")
    parser.add_argument("--angle-step", type=_step, default=10.0, metavar="DEG", help="force-angle step (default 10)")
    parser.add_argument("--table6-limit", type=_limit, metavar="N", help="compare only the first N Table 6 runs")
    parser.add_argument("--no-sensitivity", action="store_true", help="skip the viscosity/azimuth runs")
    parser.add_argument("--no-verification", action="store_true",
                        help="skip the verification runs (mesh and step convergence, analytic checks)")
    from ..params_options import add_params_options
    add_params_options(parser)
    add_json_option(parser, "the validation table (the -o document) as well")
    add_force_option(parser, "an existing -o (or its .md and .csv) that is not an earlier validation table")


def _earlier_table(path: Path) -> bool:
    """An earlier validation table, by its provenance or (older ones) by its keys."""
    import json

    if written_by(path, "validate"):
        return True
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return False
    return isinstance(data, dict) and {"targets", "table6", "solver_version"} <= set(data)


def _read_runs(path):
    import pandas as pd

    from ...io import read_csv_table

    df = read_csv_table(path, "--runs")  # a folder, bad encoding, a repeated or unnamed column: one line
    missing = {"angle_deg", "pull_mm_s", "twist_rad_s", "force_N", "time_s"} - set(df.columns)
    if missing:
        raise RsmInputError(f"--runs {path}: missing columns {', '.join(sorted(missing))}")
    from ...fit.data import numeric_column
    from ...io import cell_text
    for name in ("angle_deg", "pull_mm_s", "twist_rad_s"):
        try:
            df[name] = numeric_column(df, name).astype(float)
        except RsmInputError as exc:
            raise RsmInputError(f"--runs {path}: {exc}") from None
    for name in ("force_N", "time_s"):  # empty where a run did not end ok
        values = pd.to_numeric(df[name], errors="coerce")
        bad = (values.isna() & df[name].notna()) | values.isin([float("inf"), float("-inf")])
        if bad.any():
            row = int(bad.to_numpy().nonzero()[0][0])
            raise RsmInputError(f"--runs {path}: column {name!r} row {row + 1}: {cell_text(df[name].iloc[row])} "
                                f"is not a finite number")
        df[name] = values.astype(float)
    if "status" not in df.columns:
        df["status"] = "ok"
    df["status"] = df["status"].astype(str)
    return df


def files(args):
    """Inputs and outputs, for ``check_distinct_files``: the Markdown and CSV go beside -o."""
    out = Path(args.output)
    return ({"--runs": args.runs, "--params": args.params, "--setups": args.setups},
            {"-o": out, "its Markdown": out.with_suffix(".md"), "its CSV": out.with_suffix(".csv"),
             "--json": args.json})


def run(args) -> int:
    from ...validation.solver import count_runs, markdown, plot_curves, run_validation, table_csv

    out = Path(args.output)
    if out.suffix.lower() != ".json":
        raise RsmInputError(f"-o {out}: the output must be a .json file")
    check_overwrite(out, args.force, _earlier_table, "an earlier validation table")
    from ...validation.solver import CSV_HEADER, MARKDOWN_TITLE
    # The Markdown and CSV go beside the JSON under its name: they are guarded the same way.
    check_overwrite(out.with_suffix(".md"), args.force, starts_with(MARKDOWN_TITLE), "an earlier validation table")
    check_overwrite(out.with_suffix(".csv"), args.force, starts_with(CSV_HEADER), "an earlier validation table")
    json_path(args)
    from solver.params import load_params

    from ..params_options import base_overrides
    base, params_provenance = base_overrides(args, dataclasses.asdict(load_params()), load_params)
    params = load_params(base) if base else None  # --params file and --setup; None: the defaults
    runs = _read_runs(args.runs) if args.runs else None
    total = count_runs(args.angle_step, args.table6_limit, runs, not args.no_sensitivity, not args.no_verification)
    with ProgressBar("rsm validate", "run", total) as bar:
        report = run_validation(args.fidelity, args.angle_step, args.table6_limit, runs,
                                not args.no_sensitivity, params=params, progress=bar.update,
                                verification=not args.no_verification)
    report = {**provenance(args), **params_provenance, **report}
    write_json_atomic(out, report)
    write_text_atomic(out.with_suffix(".md"), markdown(report))
    write_text_atomic(out.with_suffix(".csv"), table_csv(report))
    pngs = plot_curves(report, out.parent)
    write_json_output(args, report)
    passed = sum(t["pass"] for t in report["targets"])
    say(args, f"wrote {out}, {out.with_suffix('.md')}, {out.with_suffix('.csv')}, "
              f"{', '.join(str(p) for p in pngs)}: {passed} of {len(report['targets'])} targets pass")
    return 0
