"""The closed-loop diagnosis: errors before and after, the effects added, the optimum under the
base and corrected models, the omnibus tests and what the design cannot tell apart."""
from __future__ import annotations

from .. import compare
from ..compare import frame_table
from ..blocks import Paragraph, Section, png_figure
from ..context import ReportStudy

ORDER = 90


def build(study: ReportStudy) -> Section:
    blocks: list = []
    blocks += study.missing("diagnose", "the closed-loop diagnosis")
    d = study.files.diagnose
    if d is not None:
        parts = compare.diagnosis_blocks(d)
        if not parts:
            blocks.append(Paragraph("The diagnosis file has no response.", "missing"))
        for fn in (compare.diagnosis_error_table, compare.diagnosis_effects_table):
            t = study.safe(fn, parts, what="diagnosis")
            if t is not None:
                blocks.append(t)
        t = study.safe(compare.diagnosis_optimum_table, d, study.paper, what="diagnosis optimum")
        if t is not None:
            blocks.append(t)
        for lbl, diag in parts:
            if diag.conclusion:
                base = f" (base: {diag.base_label})" if diag.base_label else ""
                blocks.append(Paragraph(f"{lbl}: {diag.conclusion}{base}."))
        for lbl, diag in parts:
            if diag.tests:
                blocks.append(frame_table(diag.to_frame("tests"), f"Omnibus tests on the base model's residuals ({lbl})",
                                          f"diag-tests-{lbl}"))
            if diag.ambiguous:
                groups = ["; ".join(e.label for e in g) for g in diag.ambiguous]
                blocks.append(Paragraph(f"{lbl}: effects the design cannot tell apart: " + " | ".join(groups)))
        plots = [study.resolve(path, d) for path in d.result.plots.values()]
        for p in [p for p in plots if p is not None]:
            f = png_figure(p, f"diagnose-{p.stem}", f"Drawn by rsm diagnose: {study.rel(p)}.")
            if f:
                blocks.append(f)
    return Section("diagnosis", "Closed-loop diagnosis", tuple(blocks))
