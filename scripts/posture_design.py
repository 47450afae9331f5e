"""Write a design CSV of named picking postures for `rsm run`: optima read from `rsm optimise --json`
files and fixed points given on the command line (used by scripts/demo.sh's retention study).

    python scripts/posture_design.py -o designs/postures.csv \
        --optimum retention_optimum=reports/retention_optimise.json \
        --point table10=58.402,3,2.115

A posture's name goes to the design's `run` column, which `rsm run` carries to its results.
Exit status 2 with one line for a missing file, an optimisation without a solution or a bad point.
"""
from __future__ import annotations

import argparse
import csv
import json
import re
import sys
from pathlib import Path

FACTORS = ("angle_deg", "pull_mm_s", "twist_rad_s")
# Postures are written to 0.001 of each factor's unit (deg, mm/s, rad/s). That is finer than any
# picking arm's command, and coarse enough that an optimum's last digits do not matter. Those
# digits are the optimiser's round-off: on a flat desirability they move from one CPU to another.
DECIMALS = 3
NAME = re.compile(r"^[A-Za-z0-9_.-]+$")


def _named(text: str, what: str) -> tuple[str, str]:
    name, sep, value = text.partition("=")
    if not sep or not NAME.match(name) or not value:
        raise ValueError(f"{what} {text!r} must be NAME=VALUE with NAME of letters, digits, _ . -")
    return name, value


def optimum_point(path: Path) -> tuple[float, ...]:
    """The best solution's factor values (actual units) of an `rsm optimise --json` file."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ValueError(f"cannot read optimisation {path}: {exc}") from None
    solutions = data.get("solutions") if isinstance(data, dict) else None
    if not solutions:
        raise ValueError(f"optimisation {path} has no solution")
    factors = solutions[0].get("factors", {})
    try:
        return tuple(float(factors[f]) for f in FACTORS)
    except (KeyError, TypeError, ValueError):
        raise ValueError(f"optimisation {path}: its best solution lacks one of {', '.join(FACTORS)}") from None


def fixed_point(text: str) -> tuple[float, ...]:
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != len(FACTORS):
        raise ValueError(f"point {text!r} must be {','.join(FACTORS)} as three numbers")
    return values


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("-o", "--output", required=True, metavar="CSV", help="design CSV to write")
    p.add_argument("--optimum", action="append", default=[], metavar="NAME=OPTIMISE.json",
                   help="the best solution of an rsm optimise JSON, as posture NAME (repeatable)")
    p.add_argument("--point", action="append", default=[], metavar="NAME=ANGLE,PULL,TWIST",
                   help="a fixed posture in actual units (repeatable)")
    args = p.parse_args(argv)
    try:
        rows = [(n, optimum_point(Path(v))) for n, v in (_named(o, "--optimum") for o in args.optimum)]
        rows += [(n, fixed_point(v)) for n, v in (_named(o, "--point") for o in args.point)]
        if not rows:
            raise ValueError("give at least one --optimum or --point")
        if len({n for n, _ in rows}) != len(rows):
            raise ValueError("a posture name is given twice")
    except ValueError as exc:
        print(f"posture_design: error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(("run",) + FACTORS)
        for name, values in rows:
            w.writerow((name,) + tuple(repr(round(v, DECIMALS)) for v in values))
    return 0


if __name__ == "__main__":
    sys.exit(main())
