"""``rsm report``: one self-contained HTML page (plus a Markdown twin) of a study, with the paper's
tables and figures next to ours."""
from __future__ import annotations

import sys
from pathlib import Path

from ...errors import RsmInputError
from ...report.scope import CHOICES
from ..common import (ProgressBar, add_force_option, add_json_option, add_output_option, json_path, json_to_stdout,
                      provenance, say, write_json_output)

NAME = "report"
HELP = "write the study report (HTML with embedded figures, and Markdown), beside the paper where it applies"
DESCRIPTION = (
    "Read a study folder laid out as make demo lays out the paper's study and write one HTML page that "
    "opens from disk without a server, with the paper's tables and figures next to ours, plus the same "
    "tables as Markdown beside it (.md). The files are read by these names in DIR: "
    "designs/bao2024.csv (else the one designs/*.csv), results/bao2024.csv (else the one results/*.csv), "
    "reports/fit.json, reports/optimise.json, reports/diagnose.json, reports/run.json, "
    "reports/solver_validation.json, reports/paper_fit.json and reports/paper_optimise.json (the refit of "
    "Table 6 and its optimum), and for the calibrated and retention sections the demo's files "
    "(scripts/demo.sh). A study over the paper's factors (angle_deg, pull_mm_s, twist_rad_s) is set beside "
    "the paper's Tables 6-11; a study over other factors (a design over stalk_length_mm, say) is another "
    "experiment and is reported on its own: its runs, ANOVA, equations, surfaces, optimum and diagnosis, "
    "without the paper's columns (--paper chooses either way). Missing or failed pieces are reported in "
    "the page, not as an error.")


def add_arguments(p):
    p.add_argument("--study", default=".", metavar="DIR", help="study folder (default: the current folder)")
    add_output_option(p, "HTML file to write (default: DIR/reports/index.html); the Markdown goes beside it")
    add_json_option(p)
    add_force_option(p, "an existing output that an earlier rsm report did not write")
    p.add_argument("--no-figures", action="store_true", help="tables only (much faster)")
    p.add_argument("--paper", choices=CHOICES, default="auto",
                   help="set the study beside the paper's tables (bao2024) or report it on its own (none); auto "
                        "(default): beside the paper when the study's factors are the paper's angle_deg, pull_mm_s "
                        "and twist_rad_s")


def files(args):
    """Outputs, for ``check_distinct_files``: the Markdown goes beside the HTML."""
    out = Path(args.output) if args.output else Path(args.study) / "reports" / "index.html"
    return {}, {"-o": out, "the Markdown beside -o": out.with_suffix(".md"), "--json": args.json}


def run(args) -> int:
    from ...report import write_report
    from ...report.sections import registry

    study = Path(args.study)
    if study.exists() and not study.is_dir():
        raise RsmInputError(f"--study {study} is a file; give the study folder")
    if not study.is_dir():
        raise RsmInputError(f"study folder {study} does not exist")
    out = Path(args.output) if args.output else study / "reports" / "index.html"
    if out.suffix.lower() not in (".html", ".htm"):
        raise RsmInputError(f"output {out} must end in .html")
    json_path(args)
    with ProgressBar("rsm report", "section", len(registry()), leave=False) as bar:
        written = write_report(study, out, figures=not args.no_figures, force=args.force,
                               progress=lambda title: bar.update(1), paper=args.paper)
    rep = written.report
    summary = {
        "html": str(written.html_path), "markdown": str(written.markdown_path),
        "paper": "bao2024" if rep.paper else "none",
        "sections": [s.key for s in rep.sections], "figures": written.n_figures, "tables": written.n_tables,
        "missing": [{"piece": m.piece, "path": m.path, "reason": m.reason} for m in rep.missing],
        "warnings": list(rep.warnings),
        **provenance(args),
    }
    write_json_output(args, summary)
    say(args, f"wrote {written.html_path} ({written.n_tables} tables, {written.n_figures} figures) and "
              f"{written.markdown_path}")
    if not json_to_stdout(args):  # the notes go with the summary line
        for m in rep.missing:
            print(f"  missing {m.piece}: {m.path} ({m.reason})", file=sys.stderr)
        for w in rep.warnings:
            print(f"  warning: {w}", file=sys.stderr)
    return 0
