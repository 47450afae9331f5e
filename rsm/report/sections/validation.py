"""The solver's validation: targets, pure pull, Table 6 summary, sensitivity, parameters and the
force–angle curves beside the paper's values."""
from __future__ import annotations

from ...format import number
from .. import compare, plots
from .. import curves as curves_mod
from ..blocks import Cell, Figure, Paragraph, Section, Table
from ..compare import frame_table
from ..context import ReportStudy
from ..table import text_cell

ORDER = 80


def build(study: ReportStudy) -> Section | None:
    if not study.paper and study.files.validation is None:   # an own study is not asked for one
        return None
    blocks: list = []
    blocks += study.missing("validation", "the solver validation")
    piece = study.files.validation
    v = piece.result if piece is not None else None
    if v is not None:
        for fn in (compare.validation_targets_table, compare.validation_pure_pull_table,
                   compare.validation_table6_summary):
            t = study.safe(fn, v, what="validation table")
            if t is not None:
                blocks.append(t)
        if v.sensitivity:
            blocks.append(frame_table(v.to_frame("sensitivity"), "Sensitivity to the uncertain parameters",
                                      "validation-sensitivity"))
        if v.verification:
            blocks += _verification_tables(v)
        blocks += [Paragraph(n) for n in v.notes]
        if v.params:
            blocks.append(Table("Solver parameters used", ("parameter", "value"),
                                tuple((Cell(k), text_cell(number(x) if not isinstance(x, str) else x))
                                      for k, x in v.params.items()), key="validation-params"))
    curves = study.safe(curves_mod.our_curves, v, what="force–angle curves") or []
    paper_pts = (study.safe(curves_mod.paper_points, what="paper curve points") or []) + \
        (study.safe(curves_mod.paper_table6_points, what="Table 6 curve points") or [])
    if study.figures and (curves or paper_pts):
        png = study.safe(plots.force_angle_curves, curves, paper_pts, what="force–angle figure")
        if png:
            blocks.append(Figure("force-angle", "Force and torque against angle, pull only and twist only: our solver "
                                 "(lines) and the paper's values (markers, band) from Sections 2.5–2.7 "
                                 "(Figures 25 and 27 print curves; the text gives these values).", png))
    if v is not None and not curves:
        blocks.append(Paragraph("The validation file has no force–angle curve records "
                                "(angle_deg with force_N); only the paper's values are drawn.", "missing"))
    return Section("validation", "Solver validation (Figures 25 and 27)", tuple(blocks))


def _verification_tables(v) -> list:
    """The analytic checks and the mesh and step convergence, as ``rsm validate`` recorded them."""
    blocks = []
    checks = v.to_frame("analytic")
    if len(checks):
        blocks.append(frame_table(checks, "Verification: analytic single-point checks and the energy balance",
                                  "validation-verification"))
    summary = v.to_frame("summary")
    if len(summary):
        blocks.append(frame_table(summary, "Verification: mesh and step convergence (relative changes; step: "
                                  "step_scale 1 against 1/4; mesh: each fidelity against fine at step 1/4; "
                                  "balance: largest |energy error| / external work)", "validation-convergence"))
    return blocks
