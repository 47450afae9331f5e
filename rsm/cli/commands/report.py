"""``rsm report``: one self-contained HTML page (plus a Markdown twin) of a study, with the paper's
tables and figures next to ours."""
from __future__ import annotations

import json
import sys
from pathlib import Path

from ...errors import RsmInputError

NAME = "report"
HELP = "write the study report (HTML with embedded figures, and Markdown) comparing the study with the paper"
DESCRIPTION = (
    "Read a study folder (designs/, results/, reports/*.json written by rsm design, validate, run, fit, "
    "optimise and diagnose) and write one HTML page that opens from disk without a server, with the "
    "paper's tables and figures next to ours, plus the same tables as Markdown beside it (.md). "
    "Missing or failed pieces are reported in the page, not as an error.")


def add_arguments(p):
    p.add_argument("--study", default=".", metavar="DIR", help="study folder (default: the current folder)")
    p.add_argument("-o", "--output", default=None, metavar="PATH",
                   help="HTML file to write (default: DIR/reports/index.html); the Markdown goes beside it")
    p.add_argument("--json", nargs="?", const="-", default=None, metavar="PATH",
                   help="write a machine-readable summary to PATH (stdout when PATH is omitted or '-')")
    p.add_argument("--force", action="store_true",
                   help="replace an existing output that an earlier rsm report did not write")
    p.add_argument("--no-figures", action="store_true", help="tables only (much faster)")


def run(args) -> int:
    from ... import __version__
    from ...report import write_report
    from ...report.sections import registry
    from ..io import command_line, ensure_writable, write_json_atomic

    study = Path(args.study)
    if study.exists() and not study.is_dir():
        raise RsmInputError(f"--study {study} is a file; give the study folder")
    if not study.is_dir():
        raise RsmInputError(f"study folder {study} does not exist")
    out = Path(args.output) if args.output else study / "reports" / "index.html"
    if out.suffix.lower() not in (".html", ".htm"):
        raise RsmInputError(f"output {out} must end in .html")
    json_path = None if args.json in (None, "-") else ensure_writable(args.json)
    bar = None
    if args.json is None and sys.stderr.isatty():
        from tqdm import tqdm
        bar = tqdm(total=len(registry()), desc="rsm report", unit="section", file=sys.stderr, leave=False)
    try:
        written = write_report(study, out, figures=not args.no_figures, force=args.force,
                               progress=(lambda title: bar.update(1)) if bar is not None else None)
    finally:
        if bar is not None:
            bar.close()
    rep = written.report
    summary = {
        "html": str(written.html_path), "markdown": str(written.markdown_path),
        "sections": [s.key for s in rep.sections], "figures": written.n_figures, "tables": written.n_tables,
        "missing": [{"piece": m.piece, "path": m.path, "reason": m.reason} for m in rep.missing],
        "warnings": list(rep.warnings),
        "command": command_line(args),
        "rsm_version": __version__,
    }
    if json_path is not None:
        write_json_atomic(json_path, summary)
    elif args.json == "-":
        json.dump(summary, sys.stdout, indent=2)
        sys.stdout.write("\n")
    if args.json != "-":
        print(f"wrote {written.html_path} ({written.n_tables} tables, {written.n_figures} figures) and "
              f"{written.markdown_path}")
        for m in rep.missing:
            print(f"  missing {m.piece}: {m.path} ({m.reason})", file=sys.stderr)
        for w in rep.warnings:
            print(f"  warning: {w}", file=sys.stderr)
    return 0
