"""At a glance: what the study holds, the fits' R² beside the paper's, the solver against Table 6,
the best desirability and what the diagnosis added."""
from __future__ import annotations

from ...format import STAT_LABELS, finite, number, rel_diff
from .. import compare
from ..bao2024 import FACTORS, OUR_FIT_LABEL, PAPER_FIT_LABEL, label, paper_table
from ..blocks import Cell, Paragraph, Section, Table
from ..compare import fit_sources
from ..context import ReportStudy
from ..scope import own_missing, study_factor_names

ORDER = 10


def build(study: ReportStudy) -> Section:
    return _paper_summary(study) if study.paper else _own_summary(study)


def _own_summary(study: ReportStudy) -> Section:
    """At a glance, for a study reported on its own: its fits, runs, best solution and diagnosis."""
    files = study.files
    names = study_factor_names(files) or ()
    items = [f"Study folder: {files.root.resolve()} — found: {', '.join(_present(files)) or 'nothing'}.",
             f"Factors: {', '.join(label(n) for n in names)}. The study is reported on its own: "
             + ("its factors are not the paper's (angle, pull and twist), so the paper's tables describe another "
                "experiment (`rsm report --paper bao2024` sets them beside it anyway)."
                if set(names) != set(FACTORS) else "`--paper none` was asked.")]
    for src in study.fit_sources():
        for r in src.responses:
            fit = src.response(r).fit
            items.append(f"{src.label}, {label(r)}: " + "; ".join(f"{STAT_LABELS[stat]} {number(finite(getattr(fit, stat)))}"
                                                                 for stat in ("r2", "adj_r2", "pred_r2")) + ".")
    if files.results is not None:
        frame = files.results.frame
        st = frame["status"].astype(str).value_counts() if "status" in frame.columns else {"ok": len(frame)}
        items.append(f"Runs: {len(frame)} in the results file; statuses: "
                     + ", ".join(f"{k} {int(v)}" for k, v in dict(st).items()) + ".")
    items += _best_and_diagnosis(files, ((OUR_FIT_LABEL, files.optimise),), table10=False)
    items += _orders_and_confirmation(study)
    blocks: list = [Paragraph(t) for t in items]
    blocks.append(_lacks(own_missing(files)))
    return Section("summary", "At a glance", tuple(blocks))


def _present(files) -> list[str]:
    return [name for name in ("design", "results", "validation", "run", "fit", "paper_fit", "optimise",
                              "paper_optimise", "diagnose") if getattr(files, name) is not None]


def _lacks(missing) -> Paragraph | Table:
    if not missing:
        return Paragraph("Every piece of the study is present.")
    rows = tuple((Cell(m.piece), Cell(m.path), Cell(m.reason, "missing"), Cell(m.hint)) for m in missing)
    return Table("What this study lacks", ("piece", "looked for", "why", "command that makes it"), rows, key="missing")


def _best_and_diagnosis(files, optimisations, table10: bool) -> list[str]:
    """The best desirability of each optimisation (label, piece) and what the diagnosis added."""
    items = []
    for lbl, piece in optimisations:
        sols = compare.solutions(piece)
        if sols:
            b = sols[0]
            pt = ", ".join(f"{label(k)} {number(v)}" for k, v in b.factors.items())
            rs = ", ".join(f"{label(k)} {number(compare.sol_response(b, k))}" for k in b.responses)
            items.append(f"Best desirability ({lbl}): D = {number(compare.sol_overall(b))} at {pt}; {rs}"
                         + (" (beside Table 10 in section 7)." if table10 else "."))
    for lbl, d in compare.diagnosis_blocks(files.diagnose):
        added = [e.label for e in d.effects]
        rb, ra = finite(d.error_before.cv_rmse), finite(d.error_after.cv_rmse)
        d = rel_diff(ra, rb)
        items.append(f"Diagnosis of {lbl}: " + (f"added {', '.join(added)}" if added else "nothing added")
                     + f"; cross-validated RMSE {number(rb)} → {number(ra)}" + (f" ({100 * d:+.1f}%)." if d is not None else "."))
    return items


def _orders_and_confirmation(study: ReportStudy) -> list[str]:
    """Where a fit summary suggests another order than the one fitted, and how the confirmation
    runs came out (rsm fit --fit-summary, rsm confirm)."""
    from ..own import suggested_text
    from ._demo_files import json_piece
    items = []
    for src in study.fit_sources():
        differ = [f"{suggested_text(s)} for {label(r)} (fitted: {src.fit.order_of(r)})"
                  for r, s in src.fit.summaries.items() if s.suggested != src.fit.order_of(r)]
        if differ:
            items.append(f"Fit summary ({src.label}): suggests " + "; ".join(differ) + " (section 3).")
    held = total = 0
    for name in ("paper_confirm", "confirm", "calibrated_confirm"):
        piece, _ = json_piece(study, name, "")
        rows = (piece.data.get("rows") or []) if piece is not None else []
        held += sum(bool(r.get("confirmed")) for r in rows)
        total += len(rows)
    if total:
        items.append(f"Confirmation runs: {held} of {total} comparisons confirmed (section \"Confirmation runs\").")
    return items


def _paper_summary(study: ReportStudy) -> Section:
    files = study.files
    design_summary = study.design_summary
    blocks: list = []
    items = []
    items.append(f"Study folder: {files.root.resolve()} — found: {', '.join(_present(files)) or 'nothing'}.")
    paper_stats = paper_table("fit_statistics.csv")
    for src in fit_sources(files):
        for r in src.responses:
            fit = src.response(r).fit
            parts = []
            for stat in ("r2", "adj_r2", "pred_r2"):
                ours = finite(getattr(fit, stat))
                paper = None
                if paper_stats is not None and r in set(paper_stats["response"]):
                    paper = finite(paper_stats[paper_stats["response"] == r].iloc[0][stat])
                d = rel_diff(ours, paper)
                parts.append(f"{STAT_LABELS[stat]} {number(ours)} (paper {number(paper)}"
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
    items += _best_and_diagnosis(files, ((PAPER_FIT_LABEL, files.paper_optimise), (OUR_FIT_LABEL, files.optimise)),
                                 table10=t10 is not None)
    items += _orders_and_confirmation(study)
    blocks += [Paragraph(t) for t in items]
    blocks.append(_lacks(files.missing))
    return Section("summary", "At a glance", tuple(blocks))
