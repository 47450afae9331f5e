"""Read a study's files tolerantly: every piece is optional, and what is absent or unreadable
is recorded as a ``Missing`` entry instead of raising.

The layout (written by ``rsm design``, ``rsm validate``, ``rsm run``, ``rsm fit``,
``rsm optimise`` and ``rsm diagnose``) is::

    designs/bao2024.csv (+ .factors.json)      the design
    results/bao2024.csv                         design columns + force_N, time_s, status, run_key
    reports/solver_validation.json              solver verification / validation
    reports/run.json                            the campaign summary
    reports/fit.json, reports/paper_fit.json    fits of our runs and of the paper's Table 6
    reports/optimise.json, reports/paper_optimise.json
    reports/diagnose.json                       closed-loop diagnosis

When a default name is absent a single other candidate in the same folder is used
(e.g. the only ``designs/*.csv``), so a study named differently still reports.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from ..factors import Factor, read_sidecar
from ..io import recorded_command
from .bao2024 import LAYOUT, RESPONSES


@dataclass(frozen=True)
class Missing:
    """One piece of the study that the report could not use, and why (one line)."""

    piece: str        # e.g. "diagnosis"
    path: str         # where it was looked for, relative to the study
    reason: str       # "not found", "not JSON: ...", ...
    hint: str = ""    # the command that makes it


@dataclass(frozen=True)
class JsonPiece:
    """A JSON file written by one of the commands: ``result`` is it read as the command's typed
    result (:data:`READERS`: a FitResult, OptimisationRecord, DiagnoseDocument, SolverValidation
    or RunSummary), ``data`` the JSON as parsed (for its provenance: command, rsm version)."""

    path: Path
    data: dict
    result: object = None

    @property
    def command(self) -> list[str] | None:
        cmd = self.data.get("command") if isinstance(self.data, dict) else None
        if isinstance(cmd, list):
            return [str(c) for c in cmd]
        if isinstance(cmd, str):
            return [cmd]
        return None

    @property
    def rsm_version(self) -> str | None:
        v = self.data.get("rsm_version") if isinstance(self.data, dict) else None
        return None if v is None else str(v)


@dataclass(frozen=True)
class TablePiece:
    """A CSV file of the study (design or results)."""

    path: Path
    frame: pd.DataFrame = field(repr=False)
    factors: tuple[Factor, ...] = ()


@dataclass(frozen=True)
class Study:
    """Everything the report found in a study folder. Any piece may be None."""

    root: Path
    design: TablePiece | None = None
    results: TablePiece | None = None
    validation: JsonPiece | None = None
    run: JsonPiece | None = None
    fit: JsonPiece | None = None
    paper_fit: JsonPiece | None = None
    optimise: JsonPiece | None = None
    paper_optimise: JsonPiece | None = None
    diagnose: JsonPiece | None = None
    missing: tuple[Missing, ...] = ()

    def rel(self, path: Path | str) -> str:
        try:
            return str(Path(path).resolve().relative_to(self.root.resolve()))
        except ValueError:
            return str(path)

    def missing_for(self, piece: str) -> list[Missing]:
        return [m for m in self.missing if m.piece == piece]


def _fit(data):
    from ..fit import FitResult
    return FitResult.from_dict(data)


def _optimisation(data):
    from ..optimise.record import OptimisationRecord
    return OptimisationRecord.from_dict(data)


def _diagnosis(data):
    from ..diagnose.report import DiagnoseDocument
    return DiagnoseDocument.from_dict(data)


def _validation(data):
    from ..validation.result import SolverValidation
    return SolverValidation.from_dict(data)


def _run_summary(data):
    from ..runs.summary import RunSummary
    return RunSummary.from_dict(data)


# piece -> (what it is, the reader of its typed result)
READERS = {"validation": ("solver validation", _validation), "run": ("campaign summary", _run_summary),
           "fit": ("fit", _fit), "paper_fit": ("fit", _fit),
           "optimise": ("optimisation", _optimisation), "paper_optimise": ("optimisation", _optimisation),
           "diagnose": ("diagnosis", _diagnosis)}


def _json_safe_load(path: Path):
    # Python's json accepts NaN/Infinity, which some writers emit; keep them as floats. rsm.io bounds
    # the nesting (a RecursionError is no ValueError) and turns bad encoding into a ValueError.
    from ..io import read_json
    return read_json(path)


def _relative(path: Path, root: Path) -> str:
    try:
        return str(path.relative_to(root))
    except ValueError:
        return str(path)


def absence(path: Path) -> str:
    """Why a study file is not read: a folder where the file should be, or nothing there."""
    return "a folder, not a file" if path.is_dir() else "not found"


def command_mismatch(data: dict, hint: str) -> str | None:
    """Why ``data`` is not the output of the command ``hint`` names ("rsm optimise ..."), from the command
    line it records (provenance); None when it matches or records none. Another command's JSON can read
    as this one's: a solver validation copied over optimise.json read as an optimisation with no
    solution, and the report said so instead of naming the wrong file."""
    words = hint.split()
    want = words[1] if len(words) > 1 and words[0] == "rsm" else None
    got = recorded_command(data)
    if want is None or got is None or got == want:
        return None
    return f"written by 'rsm {got}', not by 'rsm {want}'"


def table_problems(frame: pd.DataFrame, needed: tuple[str, ...]) -> tuple[str | None, str | None]:
    """(why the table cannot be used at all, why part of it cannot) for a CSV whose sections need the
    columns ``needed``: a header-only file, or one without a response column, made sections shrink
    silently. A table without rows is unusable; one without a needed column keeps its other columns."""
    if len(frame) == 0:
        return "no rows (only a header)", None
    absent = [c for c in needed if c not in frame.columns]
    if absent:
        return None, f"no {', '.join(absent)} column{'s' if len(absent) > 1 else ''} (of {', '.join(needed)})"
    return None, None


def _locate(root: Path, piece: str, missing: list[Missing], preferred: Path | None = None) -> Path | None:
    default, pattern, hint = LAYOUT[piece]
    candidates = [preferred] if preferred is not None else []
    candidates.append(root / default)
    for c in candidates:
        if c is not None and c.is_file():
            return c
    if pattern:
        found = sorted(p for p in root.glob(pattern) if p.is_file())
        if len(found) == 1:
            return found[0]
    missing.append(Missing(piece, default, absence(root / default), hint))
    return None


def _load_json(root: Path, piece: str, missing: list[Missing]) -> JsonPiece | None:
    path = _locate(root, piece, missing)
    if path is None:
        return None
    try:
        data = _json_safe_load(path)
    except (OSError, ValueError) as exc:
        missing.append(Missing(piece, str(path.relative_to(root)), f"unreadable: {exc}", LAYOUT[piece][2]))
        return None
    if not isinstance(data, dict):
        missing.append(Missing(piece, str(path.relative_to(root)), "not a JSON object", LAYOUT[piece][2]))
        return None
    wrong = command_mismatch(data, LAYOUT[piece][2])
    if wrong:
        missing.append(Missing(piece, str(path.relative_to(root)), wrong, LAYOUT[piece][2]))
        return None
    result = None
    if piece in READERS:
        what, reader = READERS[piece]
        try:
            result = reader(data)
        except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
            detail = f"{type(exc).__name__}: {exc}".splitlines()[0]
            missing.append(Missing(piece, str(path.relative_to(root)), f"not a {what} rsm wrote ({detail})",
                                   LAYOUT[piece][2]))
            return None
    return JsonPiece(path, data, result)


# piece -> the columns its sections need: the responses rsm run writes
NEEDED_COLUMNS = {"results": RESPONSES}


def _runs_short(root: Path, results: TablePiece | None, design: TablePiece | None, missing: list[Missing]) -> None:
    """A results file with fewer runs than the design, or a run without a status, was cut short (a
    truncated copy): its sections showed fewer runs without saying so."""
    if results is None or design is None:
        return
    frame = results.frame
    reason = None
    if len(frame) < len(design.frame):
        reason = f"{len(frame)} runs for the design's {len(design.frame)} (cut short?)"
    elif "status" in frame.columns and frame["status"].isna().any():
        reason = f"{int(frame['status'].isna().sum())} run(s) without a status (cut short?)"
    if reason:
        missing.append(Missing("results", _relative(results.path, root), reason, LAYOUT["results"][2]))


def _load_csv(root: Path, piece: str, missing: list[Missing], preferred: Path | None = None) -> TablePiece | None:
    path = _locate(root, piece, missing, preferred)
    if path is None:
        return None
    try:
        frame = pd.read_csv(path)
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        missing.append(Missing(piece, str(path), f"unreadable CSV: {exc}".splitlines()[0], LAYOUT[piece][2]))
        return None
    unusable, partial = table_problems(frame, NEEDED_COLUMNS.get(piece, ()))
    if unusable or partial:
        missing.append(Missing(piece, _relative(path, root), unusable or partial, LAYOUT[piece][2]))
        if unusable:
            return None
    try:
        factors = tuple(read_sidecar(path) or ())
    except Exception:  # a broken sidecar only loses the ranges, not the table
        factors = ()
    return TablePiece(path, frame, factors)


def _data_path_of(fit: JsonPiece | None, root: Path) -> Path | None:
    if fit is None:
        return None
    dp = fit.data.get("data_path")
    if not isinstance(dp, str) or not dp:
        return None
    p = Path(dp)
    for cand in (p, root / p, fit.path.parent / p):
        if cand.is_file():
            return cand
    return None


def load_study(root: str | Path) -> Study:
    """Read every piece of the study found under ``root``; never raises for a missing piece."""
    root = Path(root)
    missing: list[Missing] = []
    fit = _load_json(root, "fit", missing)
    # rsm fit records which results it fitted; prefer that file when it lies inside the study.
    preferred = _data_path_of(fit, root)
    if preferred is not None and root.resolve() not in preferred.resolve().parents:
        preferred = None
    results = _load_csv(root, "results", missing, preferred)
    design = _load_csv(root, "design", missing)
    _runs_short(root, results, design, missing)
    study = Study(
        root=root,
        design=design,
        results=results,
        validation=_load_json(root, "validation", missing),
        run=_load_json(root, "run", missing),
        fit=fit,
        paper_fit=_load_json(root, "paper_fit", missing),
        optimise=_load_json(root, "optimise", missing),
        paper_optimise=_load_json(root, "paper_optimise", missing),
        diagnose=_load_json(root, "diagnose", missing),
        missing=tuple(missing),
    )
    return study
