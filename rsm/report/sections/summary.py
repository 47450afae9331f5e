"""At a glance: what the study holds, the fits' R² beside the paper's, the solver against Table 6,
the best desirability and what the diagnosis added."""
from __future__ import annotations

from .. import compare
from ..bao2024 import OUR_FIT_LABEL, PAPER_FIT_LABEL, label, paper_table
from ..blocks import Cell, Paragraph, Section, Table
from ..compare import fit_sources
from ..context import ReportStudy
from ..load import finite
from ..table import fmt, rel_diff

ORDER = 10


def build(study: ReportStudy) -> Section:
    files = study.files
    design_summary = study.design_summary
    blocks: list = []
    items = []
    present = [name for name in ("design", "results", "validation", "run", "fit", "paper_fit", "optimise",
                                 "paper_optimise", "diagnose") if getattr(files, name) is not None]
    items.append(f"Study folder: {files.root.resolve()} — found: {', '.join(present) or 'nothing'}.")
    paper_stats = paper_table("fit_statistics.csv")
    for src in fit_sources(files):
        for r in src.responses:
            fit = src.response(r).get("fit") or {}
            parts = []
            for stat in ("r2", "adj_r2", "pred_r2"):
                ours = finite(fit.get(stat))
                paper = None
                if paper_stats is not None and r in set(paper_stats["response"]):
                    paper = finite(paper_stats[paper_stats["response"] == r].iloc[0][stat])
                d = rel_diff(ours, paper)
                parts.append(f"{compare.STAT_LABELS[stat]} {fmt(ours)} (paper {fmt(paper)}"
                             + (f", {100 * d:+.1f}%)" if d is not None else ")"))
            items.append(f"{src.label}, {label(r)}: " + "; ".join(parts) + ".")
    for r in ("force_N", "time_s"):
        if f"{r}_rms_rel" in design_summary:
            items.append(f"Our solver vs Table 6, {label(r)}: RMS relative difference "
                         f"{100 * design_summary[f'{r}_rms_rel']:.1f}%, largest {100 * design_summary[f'{r}_max_rel']:+.1f}%.")
    if files.results is not None:
        st = design_summary.get("statuses", {})
        items.append(f"Our runs: {design_summary.get('n_results', 0)} in the results file; statuses: "
                     + ", ".join(f"{k} {v}" for k, v in st.items()) + ".")
    t10 = paper_table("table10_optimum.csv")
    for lbl, piece in ((PAPER_FIT_LABEL, files.paper_optimise), (OUR_FIT_LABEL, files.optimise)):
        sols = compare.solutions(piece)
        if sols:
            b = sols[0]
            pt = ", ".join(f"{label(k)} {fmt(v)}" for k, v in (b.get("factors") or {}).items())
            rs = ", ".join(f"{label(k)} {fmt(compare.sol_response(b, k))}" for k in (b.get("responses") or {}))
            items.append(f"Best desirability ({lbl}): D = {fmt(compare.sol_overall(b))} at {pt}; {rs}"
                         + (" (beside Table 10 in section 7)." if t10 is not None else "."))
    for lbl, b in compare.diagnosis_blocks(files.diagnose):
        before, after = b.get("error_before") or {}, b.get("error_after") or {}
        added = [str(e.get("label")) for e in b.get("effects") or [] if isinstance(e, dict)]
        rb, ra = finite(before.get("cv_rmse")), finite(after.get("cv_rmse"))
        d = rel_diff(ra, rb)
        items.append(f"Diagnosis of {lbl}: " + (f"added {', '.join(added)}" if added else "nothing added")
                     + f"; cross-validated RMSE {fmt(rb)} → {fmt(ra)}" + (f" ({100 * d:+.1f}%)." if d is not None else "."))
    blocks += [Paragraph(t) for t in items]
    if files.missing:
        rows = tuple((Cell(m.piece), Cell(m.path), Cell(m.reason, "missing"), Cell(m.hint)) for m in files.missing)
        blocks.append(Table("What this study lacks", ("piece", "looked for", "why", "command that makes it"),
                            rows, key="missing"))
    else:
        blocks.append(Paragraph("Every piece of the study is present."))
    return Section("summary", "At a glance", tuple(blocks))
