"""The demo's study (scripts/demo.sh steps 4-7) rebuilt in a folder from fixed solver outputs, and
the tables of every Markdown file it writes, so the tables of two versions of the code can be
compared (tests/test_demo_tables.py; issue 16, acceptance 1).

The solver's outputs (design, results, run summary, validation) are inputs here, copied from
tests/data/demo_baseline/inputs/: the comparison is of what fit, optimise, diagnose and report
make of them. ``python tests/demo_tables.py OUT`` writes the baseline with whatever code is on
the path (that is how tests/data/demo_baseline/ was made, from main at db2f33f).
"""
from __future__ import annotations

import os
import re
import shutil
import sys
from contextlib import contextmanager
from pathlib import Path

INPUTS = Path(__file__).parent / "data" / "demo_baseline" / "inputs"
FACTORS = "angle_deg,pull_mm_s,twist_rad_s"
GOALS = ["--goal", "force_N=min:5:15", "--goal", "time_s=min:0.7:1.3"]
BOUNDS = ["--bound", "angle_deg=0:90", "--bound", "pull_mm_s=0:10"]
PAPER_POINT = "angle_deg=58.402,pull_mm_s=3,twist_rad_s=2.115"
# The report's tables that hold this machine's state rather than the study's numbers.
MACHINE_TABLES = ("Versions", "Command lines", "Files read")


@contextmanager
def _cwd(path: Path):
    old = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(old)


def build_demo_study(root: Path) -> list[Path]:
    """Run the demo's steps 4-7 on the fixed inputs in ``root``; the Markdown files written."""
    from rsm.cli import main
    from rsm.reference import reference_path
    from rsm.report import write_report

    shutil.copytree(INPUTS, root, dirs_exist_ok=True)
    paper = str(reference_path("table6_runs.csv"))
    steps = [
        ["fit", "results/bao2024.csv", "--factors", FACTORS, "--response", "force_N", "--response", "time_s",
         "--json", "reports/fit.json", "--report-dir", "reports", "--name", "fit", "-q"],
        ["fit", paper, "--factors", FACTORS, "--response", "force_N", "--response", "time_s",
         "--range", "twist_rad_s=0:3.14", "--json", "reports/paper_fit.json", "--report-dir", "reports",
         "--name", "paper_fit", "--compare", "bao2024", "-q"],
        ["optimise", "reports/fit.json", *GOALS, *BOUNDS, "--bound", "twist_rad_s=0:3.14", "--at", PAPER_POINT,
         "--json", "reports/optimise.json", "--report-dir", "reports", "--name", "optimise"],
        ["optimise", "reports/paper_fit.json", *GOALS, *BOUNDS, "--bound", "twist_rad_s=0:3.14",
         "--at", PAPER_POINT, "--json", "reports/paper_optimise.json", "--report-dir", "reports",
         "--name", "paper_optimise"],
        ["diagnose", paper, "--factors", FACTORS, "--response", "force_N", "--response", "time_s",
         "--order-column", "order", "--range", "twist_rad_s=0:3.14", "--seed", "1", *GOALS, *BOUNDS,
         "--bound", "twist_rad_s=0:1.57", "--at", PAPER_POINT, "--json", "reports/diagnose.json",
         "--report-dir", "reports", "--name", "diagnose"],
    ]
    with _cwd(root):
        for args in steps:
            code = main(args)
            if code != 0:
                raise RuntimeError(f"rsm {' '.join(args)} exited {code}")
        write_report(Path("."), Path("reports/index.html"), figures=False)
    return sorted((root / "reports").glob("*.md"))


_SEPARATOR = re.compile(r"^\|?\s*:?-{3,}")
_NUMBER = re.compile(r"[-+−]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?%?")


def markdown_tables(text: str) -> dict[str, list[list[str]]]:
    """Every pipe table of a Markdown text, by the heading above it (numbered when repeated):
    rows of stripped cell texts, the header row first, separator rows dropped."""
    tables: dict[str, list[list[str]]] = {}
    heading, current = "(top)", None
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("#"):
            heading, current = s.lstrip("#").strip(), None
            continue
        if not s.startswith("|"):
            current = None
            continue
        if current is None:
            name, k = heading, 2
            while name in tables:
                name, k = f"{heading} ({k})", k + 1
            current = tables.setdefault(name, [])
        if _SEPARATOR.match(s.replace("|", "", 1)) and set(s) <= set("|-: "):
            continue
        current.append([c.strip() for c in re.split(r"(?<!\\)\|", s.strip("|"))])
    return tables


def numbers(rows: list[list[str]]) -> list[str]:
    """The numbers of a table's cells, in order, as written."""
    return [n for row in rows for cell in row for n in _NUMBER.findall(cell)]


if __name__ == "__main__":
    out = Path(sys.argv[1])
    for p in build_demo_study(out):
        print(p)
