"""Design and responses: Table 6 with our solver's responses beside the paper's, the parity plot,
runs at other settings and the campaign summary."""
from __future__ import annotations

import numpy as np

from .. import compare, plots
from ..bao2024 import FACTORS, RESPONSES, label, paper_table
from ..blocks import Cell, Figure, Section, Table
from ..context import ReportStudy
from ..load import finite
from ..table import fmt, text_cell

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
    if files.run is not None:
        flat = {}
        for k, v in files.run.data.items():
            if k in ("rsm_version", "command", "paths_written"):
                continue
            if isinstance(v, dict) and all(not isinstance(x, (dict, list)) for x in v.values()):
                v = ", ".join(f"{a}: {fmt(b) if not isinstance(b, str) else b}" for a, b in v.items())
            if not isinstance(v, (dict, list)):
                flat[k] = v
        if flat:
            blocks.append(Table("Campaign summary (reports/run.json)", ("field", "value"),
                                tuple((Cell(k), text_cell(fmt(v) if not isinstance(v, str) else v))
                                      for k, v in flat.items()), key="run-summary"))
    return Section("design", "Design and responses (Table 6)", tuple(blocks))
