"""Reading and checking a design CSV before any run starts; writing the results CSV.

A design has one column per input the solver declares (``INPUT_NAMES``; this project's solver:
``angle_deg``, ``pull_mm_s``, ``twist_rad_s``) and optionally a ``run`` label column and a
``block`` column (``rsm design --blocks``), both carried to the results as written. A column
named after one of the solver's parameters (``solver/params.toml``'s or an effect's, e.g.
``stalk_length_mm``) sets that parameter for its row: a study over the apple's properties as
well as the motion (``DesignFile.parameters``; ``rsm run`` checks each row's set with the solver's
loader). An input the design does not vary may be given once for every run instead of as a
column (``rsm run --input twist_rad_s=0``). Any other column is an error, as is an empty design
or an impossible value (checked with the solver's own ``INPUT_TYPE``, e.g. ``LoadCase``). Cell
text is kept as written so the results CSV repeats the design exactly. The results have one column per output the solver declares (``OUTPUT_NAMES``).
"""
from __future__ import annotations

import csv
import difflib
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
    parameters: tuple[dict, ...] = ()     # per row, the solver parameters its columns set (empty: none)

    @property
    def parameter_columns(self) -> tuple[str, ...]:
        """The columns that name a solver parameter, in file order."""
        return tuple(self.parameters[0]) if self.parameters and self.parameters[0] else ()

    def label(self, i: int) -> str:
        if LABEL_COLUMN in self.columns:
            return f"run {self.cells[i][self.columns.index(LABEL_COLUMN)]}"
        return f"row {i + 1}"


def read_design(path: str | Path, solver: SolverIO | None = None, parameters: dict | None = None,
                fixed: dict | None = None) -> DesignFile:
    """Read and check a design for the solver whose names ``solver`` gives (default: this project's).

    ``parameters``: the solver's parameters with their defaults (``solvers.solver_defaults``); a
    column of one of these names is a parameter column, read as a number (as text where the
    default is text). Without it, only the solver's inputs, ``run`` and ``block`` are columns.
    ``fixed``: inputs the design has no column for (name -> the value's text, ``rsm run --input``),
    the same for every row; they are appended as columns, so the results CSV records them."""
    solver = solver or solver_io(DEFAULT_SOLVER)
    input_names = solver.input_names
    parameters = parameters or {}
    path = Path(path)
    text = read_text(path, "design")  # UTF-8; a spreadsheet may start the file with a BOM
    rows = csv_rows(text, f"design {path}")
    if not rows:
        raise RsmInputError(f"design {path} is empty")
    header = tuple(c.strip() for c in rows[0])
    check_unique_columns(header, f"design {path}")
    unknown = [c for c in header if c not in input_names and c not in (LABEL_COLUMN, BLOCK_COLUMN)
               and c not in parameters]
    if unknown:
        also = " or a solver parameter" if parameters else ""
        close = difflib.get_close_matches(unknown[0], [*input_names, *parameters], n=1)
        hint = (f"did you mean {close[0]!r}?" if close
                else f"expected {', '.join(input_names)} and optionally {LABEL_COLUMN}")
        raise RsmInputError(f"design {path}: column {unknown[0]!r} is not a solver input{also} ({hint})")
    param_columns = [c for c in header if c in parameters and c not in input_names]
    fixed = dict(fixed or {})
    for name in fixed:
        if name not in input_names:
            raise RsmInputError(f"--input {name}: the solver has no input of that name "
                                f"(its inputs: {', '.join(input_names)})")
        if name in header:
            raise RsmInputError(f"--input {name}: the design {path} has a column {name} already")
    missing = [n for n in input_names if n not in header and n not in fixed]
    if missing:
        raise RsmInputError(f"design {path} lacks the solver input column {missing[0]} "
                            f"(or give one value for every run: --input {missing[0]}=VALUE)")
    body = rows[1:]
    if not body:
        raise RsmInputError(f"design {path} has no runs")
    n_fields = len(header)
    # the fixed inputs become columns after the design's, so the results say what every run had
    header = header + tuple(fixed)
    cells, inputs, row_parameters = [], [], []
    for i, row in enumerate(body):
        where = f"design {path} line {i + 2}"
        if len(row) != n_fields:
            raise RsmInputError(f"{where} has {len(row)} fields, the header {n_fields}")
        row = tuple(c.strip() for c in row) + tuple(str(v).strip() for v in fixed.values())
        values = {n: parse_number(row[header.index(n)], f"{where} {n}") for n in input_names}
        try:
            solver.make_inputs(**values)
        except (ValueError, TypeError) as exc:  # the solver's own check of its inputs (SolverInputError is a ValueError)
            raise RsmInputError(f"{where}: {exc}") from None
        cells.append(row)
        inputs.append(values)
        if param_columns:
            row_parameters.append({n: (row[header.index(n)] if isinstance(parameters[n], str)
                                       else parse_number(row[header.index(n)], f"{where} {n}"))
                                   for n in param_columns})
    return DesignFile(path, header, tuple(cells), tuple(inputs), tuple(row_parameters))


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
