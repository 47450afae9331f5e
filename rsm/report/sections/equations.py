"""The fitted equations of both fits, and their coefficients beside the paper's Eqs. (12)-(13)."""
from __future__ import annotations

from .. import compare, own
from ..bao2024 import label
from ..blocks import Equation, Section
from ..compare import fit_sources
from ..context import ReportStudy

ORDER = 40


def build(study: ReportStudy) -> Section:
    files = study.files
    blocks: list = []
    if not study.paper:
        blocks += study.missing("fit", "the fit of our runs")
        sources = study.fit_sources()
        for r in own.responses_of(sources):
            for src in sources:
                resp = src.response(r)
                if resp is None:
                    continue
                for units in ("coded", "actual"):
                    blocks.append(Equation(f"{label(r)} — {src.label}", units, resp.equation(units)))
                for units in ("actual", "coded"):
                    t = study.safe(own.coefficient_table, src, r, units, what=f"coefficients {r}")
                    if t is not None:
                        blocks.append(t)
                t = study.safe(own.canonical_table, src, r, what=f"canonical analysis {r}")
                if t is not None:
                    blocks.append(t)
        return Section("equations", "Fitted equations", tuple(blocks))
    if not fit_sources(files):
        blocks += study.missing("fit", "the fit of our runs")
        blocks += study.missing("paper_fit", "the refit of Table 6")
    for r in compare.responses_of(files):
        for src, units, text in compare.equations(files, r):
            blocks.append(Equation(f"{label(r)} — {src}", units, text))
        for fn in (compare.coefficient_table, compare.coded_coefficient_table):
            t = study.safe(fn, files, r, what=f"coefficients {r}")
            if t is not None:
                blocks.append(t)
    return Section("equations", "Fitted equations (Eqs. 12 and 13)", tuple(blocks))
