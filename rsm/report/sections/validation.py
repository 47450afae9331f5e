"""The solver's validation: targets, pure pull, Table 6 summary, sensitivity, parameters and the
force–angle curves beside the paper's values."""
from __future__ import annotations

from .. import compare, plots
from .. import curves as curves_mod
from ..blocks import Cell, Figure, Paragraph, Section, Table, png_figure
from ..context import ReportStudy
from ..table import fmt, text_cell

ORDER = 80


def build(study: ReportStudy) -> Section:
    blocks: list = []
    blocks += study.missing("validation", "the solver validation")
    v = study.files.validation
    if v is not None:
        known = [study.safe(fn, v, what="validation table") for fn in
                 (compare.validation_targets_table, compare.validation_pure_pull_table,
                  compare.validation_table6_summary)]
        known = [t for t in known if t is not None]
        if known:
            blocks += known
            if isinstance(v.data.get("sensitivity"), list) and v.data["sensitivity"]:
                blocks += compare.generic_tables(v.data["sensitivity"], "Sensitivity to the uncertain parameters",
                                                 "validation-sensitivity")
            blocks += [Paragraph(str(n)) for n in v.data.get("notes") or []]
            params = v.data.get("params")
            if isinstance(params, dict):
                blocks.append(Table("Solver parameters used", ("parameter", "value"),
                                    tuple((Cell(k), text_cell(fmt(x) if not isinstance(x, str) else x))
                                          for k, x in params.items()), key="validation-params"))
        else:  # a validation file of another form: show its record lists as they are
            for t in study.safe(compare.generic_tables, v.data, "Solver validation", "validation",
                                what="validation tables") or []:
                blocks.append(t)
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
    for p in study.pngs_named_by(v):
        f = png_figure(p, f"val-{p.stem}", f"Drawn by rsm validate: {study.rel(p)}.")
        if f:
            blocks.append(f)
    return Section("validation", "Solver validation (Figures 25 and 27)", tuple(blocks))
