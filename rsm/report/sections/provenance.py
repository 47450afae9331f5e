"""Provenance: package versions, the command line of every file, the files read (with hashes)
and the run keys."""
from __future__ import annotations

import hashlib
import importlib.metadata as md
import shlex
from pathlib import Path

from ... import __version__ as RSM_VERSION
from .. import compare
from ..blocks import Cell, Paragraph, Section, Table
from ..context import ReportStudy
from ..scope import NOT_ASKED_OF_OWN_STUDY

ORDER = 100

VERSION_PACKAGES = ("rsm-apple", "numpy", "scipy", "pandas", "statsmodels", "scikit-fem", "pydoe", "dask",
                    "distributed", "matplotlib", "jinja2")


def package_versions() -> dict[str, str]:
    out = {}
    for name in VERSION_PACKAGES:
        try:
            out[name] = md.version(name)
        except md.PackageNotFoundError:
            out[name] = "not installed"
    return out


def solver_version() -> str:
    try:
        import solver
        return str(getattr(solver, "SOLVER_VERSION", "unknown"))
    except Exception:  # noqa: BLE001
        return "not importable"


def build(study: ReportStudy) -> Section:
    files = study.files
    blocks: list = []
    versions = {"rsm (this report)": RSM_VERSION, "solver.SOLVER_VERSION": solver_version()}
    versions.update(package_versions())
    blocks.append(Table("Versions", ("package", "version"), tuple((Cell(k), Cell(v)) for k, v in versions.items()),
                        key="versions"))
    rows = []
    for name in ("validation", "run", "paper_fit", "fit", "paper_optimise", "optimise", "diagnose"):
        piece = getattr(files, name)
        if piece is None and not study.paper and name in NOT_ASKED_OF_OWN_STUDY:
            continue
        if piece is None:
            rows.append((Cell(name), Cell("—", "missing"), Cell("missing", "missing"), Cell("")))
            continue
        cmd = piece.command
        rows.append((Cell(name), Cell(study.rel(piece.path)),
                     Cell(shlex.join(cmd) if cmd else "no command recorded", "code" if cmd else "missing"),
                     Cell(piece.rsm_version or "—")))
    blocks.append(Table("Command lines", ("piece", "file", "command", "rsm version"), tuple(rows), key="commands"))
    read = []
    for name in ("design", "results", "validation", "run", "paper_fit", "fit", "paper_optimise", "optimise",
                 "diagnose"):
        piece = getattr(files, name)
        if piece is not None:
            try:
                data = Path(piece.path).read_bytes()
            except OSError:
                continue
            read.append((Cell(name), Cell(study.rel(piece.path)), Cell(f"{len(data):,}", "num"),
                         Cell(hashlib.sha256(data).hexdigest()[:16], "code")))
    if read:
        blocks.append(Table("Files read", ("piece", "file", "bytes", "sha256 (first 16)"), tuple(read),
                            key="files"))
    if files.results is not None and "run_key" in files.results.frame.columns:
        f = files.results.frame
        run_col = "run" if "run" in f.columns else None
        rk = []
        for i, row in f.iterrows():
            rk.append((Cell(str(row[run_col]) if run_col else str(i + 1), "num"), Cell(str(row["run_key"]), "code"),
                       Cell(compare.status_of(row))))
        blocks.append(Table(f"Run keys ({study.rel(files.results.path)})", ("run", "run key", "status"), tuple(rk),
                            key="run-keys"))
    elif files.results is not None:
        blocks.append(Paragraph("The results file has no run_key column.", "missing"))
    else:
        blocks.append(Paragraph("No results file, so no run keys.", "missing"))
    blocks.append(Paragraph(f"Report generated {study.generated} by rsm {RSM_VERSION}."))
    return Section("provenance", "Provenance", tuple(blocks))
