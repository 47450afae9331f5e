"""Reading and checking a design CSV before any run starts; writing the results CSV.

A design has one column per input the solver declares (``INPUT_NAMES``; this project's solver:
``angle_deg``, ``pull_mm_s``, ``twist_rad_s``) and optionally a ``run`` label column and a
``block`` column (``rsm design --blocks``), both carried to the results as written; any other
column is an error, as is an empty design or an impossible value (checked with the solver's own
``INPUT_TYPE``, e.g. ``LoadCase``). Cell text is kept as written so the results CSV repeats the
design exactly. The results have one column per output the solver declares (``OUTPUT_NAMES``).
"""
from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

from ..errors import RsmInputError
from ..factors import parse_number
from ..io import check_unique_columns, csv_rows, read_text
from .solvers import DEFAULT_SOLVER, SolverIO, solver_io

LABEL_COLUMN = "run"
BLOCK_COLUMN = "block"  # a blocked design's block label: not a solver input, carried to the results
# after the solver's outputs; outcome is last so that readers of the columns before it by position are unaffected
STATUS_COLUMNS = ("status", "reason", "run_key", "outcome")


@dataclass(frozen=True)
class DesignFile:
    path: Path
    columns: tuple[str, ...]              # as in the file
    cells: tuple[tuple[str, ...], ...]    # cell text per row, in file order
    inputs: tuple[dict, ...]              # solver inputs (floats) per row

    def label(self, i: int) -> str:
        if LABEL_COLUMN in self.columns:
            return f"run {self.cells[i][self.columns.index(LABEL_COLUMN)]}"
        return f"row {i + 1}"


def read_design(path: str | Path, solver: SolverIO | None = None) -> DesignFile:
    """Read and check a design for the solver whose names ``solver`` gives (default: this project's)."""
    solver = solver or solver_io(DEFAULT_SOLVER)
    input_names = solver.input_names
    path = Path(path)
    text = read_text(path, "design")  # UTF-8; a spreadsheet may start the file with a BOM
    rows = csv_rows(text, f"design {path}")
    if not rows:
        raise RsmInputError(f"design {path} is empty")
    header = tuple(c.strip() for c in rows[0])
    check_unique_columns(header, f"design {path}")
    unknown = [c for c in header if c not in input_names and c not in (LABEL_COLUMN, BLOCK_COLUMN)]
    if unknown:
        raise RsmInputError(f"design {path}: column {unknown[0]!r} is not a solver input "
                            f"(expected {', '.join(input_names)} and optionally {LABEL_COLUMN})")
    missing = [n for n in input_names if n not in header]
    if missing:
        raise RsmInputError(f"design {path} lacks the solver input column {missing[0]}")
    body = rows[1:]
    if not body:
        raise RsmInputError(f"design {path} has no runs")
    cells, inputs = [], []
    for i, row in enumerate(body):
        where = f"design {path} line {i + 2}"
        if len(row) != len(header):
            raise RsmInputError(f"{where} has {len(row)} fields, the header {len(header)}")
        row = tuple(c.strip() for c in row)
        values = {n: parse_number(row[header.index(n)], f"{where} {n}") for n in input_names}
        try:
            solver.make_inputs(**values)
        except (ValueError, TypeError) as exc:  # the solver's own check of its inputs (SolverInputError is a ValueError)
            raise RsmInputError(f"{where}: {exc}") from None
        cells.append(row)
        inputs.append(values)
    return DesignFile(path, header, tuple(cells), tuple(inputs))


def _number(value) -> str:
    return "" if value is None else repr(float(value))


# a population summary's statistics (rsm.population.study): every column but the design's
POPULATION_MARKERS = ("n_apples", "retention_rate")


def computed_columns(header, output_names: tuple[str, ...]) -> tuple[str, ...]:
    """The columns of a table ``rsm run`` wrote that its runs computed: a results or apples CSV's
    solver outputs (``output_names``) and status columns (told by the status columns ending its
    header), or every statistic of a population summary (told by its ``n_apples`` and
    ``retention_rate``; all but ``run``, ``block`` and the columns before ``n_apples``). Empty
    for any other table. An apples CSV's sampled properties are the apples' own, not outputs."""
    header = tuple(str(c) for c in header)
    if all(m in header for m in POPULATION_MARKERS):
        return header[header.index("n_apples"):]
    if header[-len(STATUS_COLUMNS):] == STATUS_COLUMNS:
        return tuple(c for c in header if c in output_names or c in STATUS_COLUMNS)
    return ()


def results_csv(design: DesignFile, rows: list[dict], output_names: tuple[str, ...]) -> str:
    """The results table: design columns as written, then the solver's ``output_names``, status,
    reason, key and outcome.

    ``rows[i]`` is the store row of design row ``i``; outputs are empty unless its status is ok.
    ``outcome`` is what the solver reports (this one: detached, stalk_broken or no_separation; ''
    for no_load, failed, timeout and rows of a store written before outcomes existed).
    """
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(design.columns + tuple(output_names) + STATUS_COLUMNS)
    for cells, row in zip(design.cells, rows):
        ok = row["status"] == "ok"
        outputs = tuple(_number(row["outputs"].get(n)) if ok else "" for n in output_names)
        writer.writerow(cells + outputs + (row["status"], row["reason"] or "", row["run_key"], row.get("outcome") or ""))
    return out.getvalue()
