"""Design and responses: Table 6 with our solver's responses beside the paper's, the parity plot,
runs at other settings and the campaign summary."""
from __future__ import annotations

import numpy as np

from ...format import finite, number
from .. import compare, own, plots
from ..bao2024 import FACTORS, RESPONSES, label, paper_table
from ..blocks import Cell, Figure, Section, Table
from ..context import ReportStudy
from ..table import text_cell

ORDER = 20


def _parity_png(study: ReportStudy) -> bytes | None:
    """Our solver's responses against Table 6's at the same settings."""
    paper = paper_table("table6_runs.csv")
    if study.files.results is None or paper is None:
        return None
    frame = study.files.results.frame
    matches = compare.match_rows(paper, frame, list(FACTORS))
    pairs = []
    for r in RESPONSES:
        ours = []
        for j in matches:
            row = frame.iloc[j] if j is not None else None
            ok = row is not None and r in row.index and compare.status_of(row) == "ok"
            v = finite(row[r]) if ok else None
            ours.append(np.nan if v is None else v)
        pairs.append((label(r), paper[r].to_numpy(float), np.asarray(ours, float), paper["angle_deg"].to_numpy(float)))
    return plots.parity(pairs, "Our solver against the paper's Table 6")


def build(study: ReportStudy) -> Section:
    files = study.files
    blocks: list = []
    blocks += study.missing("design", "the design")
    blocks += study.missing("results", "our solver's results")
    if not study.paper:
        t = study.safe(own.runs_table, files, study.rel, what="runs table")
        if t is not None:
            blocks.append(t)
        blocks += _campaign(study)
        return Section("design", study.title("Design and responses", "Table 6"), tuple(blocks))
    got = study.design_comparison
    if got is not None:
        blocks.append(got[0])
    if study.figures and files.results is not None:
        png = study.safe(_parity_png, study, what="parity plot")
        if png:
            blocks.append(Figure("parity", "Our solver's responses against the paper's Table 6 at the same settings "
                                 "(runs without a response are left out).", png))
    extra = study.safe(compare.extra_runs_table, files, what="extra runs")
    if extra is not None:
        blocks.append(extra)
    blocks += _campaign(study)
    return Section("design", study.title("Design and responses", "Table 6"), tuple(blocks))


def _campaign(study: ReportStudy) -> list:
    run = study.files.run
    if run is None:
        return []
    rows = run.result.to_frame().to_dict("records")
    return [Table(f"Campaign summary ({study.rel(run.path)})", ("field", "value"),
                  tuple((Cell(r["field"]), text_cell(number(r["value"]))) for r in rows), key="run-summary")]
