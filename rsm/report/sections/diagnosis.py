"""The closed-loop diagnosis: errors before and after, the effects added, the optimum under the
base and corrected models, the omnibus tests and what the design cannot tell apart."""
from __future__ import annotations

from .. import compare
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
            blocks.append(Paragraph("The diagnosis file has no error_before/error_after.", "missing"))
        for fn in (compare.diagnosis_error_table, compare.diagnosis_effects_table):
            t = study.safe(fn, parts, what="diagnosis")
            if t is not None:
                blocks.append(t)
        t = study.safe(compare.diagnosis_optimum_table, d, what="diagnosis optimum")
        if t is not None:
            blocks.append(t)
        for lbl, b in parts:
            if isinstance(b.get("conclusion"), str):
                base = f" (base: {b['base']})" if isinstance(b.get("base"), str) else ""
                blocks.append(Paragraph(f"{lbl}: {b['conclusion']}{base}."))
        for lbl, b in parts:
            tests = [x for x in b.get("tests") or [] if isinstance(x, dict)]
            if tests:
                blocks += compare.generic_tables(tests, f"Omnibus tests on the base model's residuals ({lbl})",
                                                f"diag-tests-{lbl}")
            amb = b.get("ambiguous") or []
            if amb:
                groups = ["; ".join(str(e.get("label", e)) if isinstance(e, dict) else str(e) for e in g)
                          if isinstance(g, list) else str(g) for g in amb]
                blocks.append(Paragraph(f"{lbl}: effects the design cannot tell apart: " + " | ".join(groups)))
        for p in study.pngs_named_by(d):
            f = png_figure(p, f"diagnose-{p.stem}", f"Drawn by rsm diagnose: {study.rel(p)}.")
            if f:
                blocks.append(f)
    return Section("diagnosis", "Closed-loop diagnosis", tuple(blocks))
