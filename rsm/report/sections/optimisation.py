"""The desirability optimum of both fits beside Table 10, Table 10's point under each model, the
solutions and the D contour."""
from __future__ import annotations

import numpy as np

from ...format import number
from .. import compare, plots
from ..bao2024 import OUR_FIT_LABEL, PAPER_FIT_LABEL, label, paper_table
from ..blocks import Cell, Figure, Paragraph, Section, Table, png_figure
from ..context import ReportStudy
from ..table import num_cell
from ..load import JsonPiece

ORDER = 70


def d_contour_png(piece: JsonPiece, study: ReportStudy, lbl: str) -> bytes | None:
    """D over the optimisation's two plot factors (others at the best solution), from its goals
    and the fit it read, with the optimiser's own desirability functions."""
    from ...fit.model import load_models
    from ...optimise import desirability as dfun

    record = piece.result
    fit_path = study.resolve(record.fit_path, piece)
    sols = compare.solutions(piece)
    if fit_path is None or not sols:
        return None
    models = load_models(fit_path)
    factors = next(iter(models.values())).factors
    names = [f.name for f in factors]
    goals = list(record.goals)
    if not goals:
        return None
    fx, fy = (record.plot_factors or names[:2])[:2]
    bounds = {b.name: (b.low, b.high) for b in record.bounds}
    best = {n: compare.sol_factor(sols[0], n) for n in names}
    (x0, x1), (y0, y1) = (bounds.get(fx, (factors[names.index(fx)].low, factors[names.index(fx)].high)),
                          bounds.get(fy, (factors[names.index(fy)].low, factors[names.index(fy)].high)))
    XX, YY = np.meshgrid(np.linspace(x0, x1, 101), np.linspace(y0, y1, 101))
    X = np.column_stack([XX.ravel() if n == fx else YY.ravel() if n == fy else np.full(XX.size, best[n])
                         for n in names])
    ds = []
    for g in goals:
        y = X[:, names.index(g.name)] if g.on_factor else models[g.name].predict(X)
        ds.append(g.desirability(y))
    D = dfun.overall(np.stack(ds, axis=-1), [g.importance for g in goals], [g.counted for g in goals])
    marks = [(best[fx], best[fy], "best solution")]
    t10 = paper_table("table10_optimum.csv") if study.paper else None
    if t10 is not None and fx in t10.columns and fy in t10.columns:
        marks.append((float(t10.iloc[0][fx]), float(t10.iloc[0][fy]), f"Table 10's {label(fx)} and {label(fy)}"))
    others = ", ".join(f"{label(n)} = {number(best[n])}" for n in names if n not in (fx, fy))
    return plots.contour_map(XX, YY, D.reshape(XX.shape), label(fx), label(fy), "overall desirability D (–)",
                             f"D ({lbl}); {others}", marks)


def poe_table(piece: JsonPiece | None, lbl: str) -> Table | None:
    """The propagation of error the optimisation reported (rsm optimise --factor-sd), or None."""
    poe = (piece.result.document.get("propagation_of_error") if piece is not None else None) or {}
    rows = poe.get("rows") or []
    if not rows:
        return None
    sds = ", ".join(f"{label(k)} {number(v)}" for k, v in (poe.get("factor_sd") or {}).items())
    cells = []
    for r in rows:
        share = r.get("first_order_share") or {}
        top = max(share, key=share.get) if share else None
        cells.append((Cell(str(r.get("label"))), Cell(label(str(r.get("response")))), num_cell(r.get("mean")),
                      num_cell(r.get("poe")), num_cell(r.get("from_factors_sd")), num_cell(r.get("residual_sd")),
                      Cell(f"{label(top)} ({100 * share[top]:.0f}%)" if top else "—"),
                      Cell(f"{100 * r['curvature_share']:.0f}%" if "curvature_share" in r else "—", "num")))
    return Table(f"Propagation of error ({lbl}): each factor off its setting by a normal error of sd {sds}",
                 ("point", "response", "predicted", "POE", "from the factors", "residual sd", "largest slope share",
                  "curvature share"),
                 tuple(cells), key=f"poe-{lbl}",
                 notes=("POE = sqrt(variance transmitted from the factors' errors + residual variance), exact for a "
                        "model of order at most two; point: the solution's rank, or the --at point.",))


def build(study: ReportStudy) -> Section:
    files = study.files
    blocks: list = []
    if study.paper:
        blocks += study.missing("paper_optimise", "the optimisation of the refit of Table 6")
    blocks += study.missing("optimise", "the optimisation of our fit")
    for fn, what in ((compare.optimum_table, "optimum"), (compare.table10_point_table, "Table 10 point")):
        t = study.safe(fn, files, what=what) if study.paper else None
        if t is not None:
            blocks.append(t)
    optimisations = ((PAPER_FIT_LABEL, files.paper_optimise), (OUR_FIT_LABEL, files.optimise))
    for lbl, piece in optimisations if study.paper else optimisations[1:]:
        t = study.safe(compare.solutions_table, piece, lbl, what=f"solutions {lbl}")
        if t is not None:
            blocks.append(t)
        t = study.safe(poe_table, piece, lbl, what=f"propagation of error {lbl}")
        if t is not None:
            blocks.append(t)
        overlay = piece.result.document.get("overlay") if piece is not None else None
        path = study.resolve(overlay, piece) if overlay else None
        f = png_figure(path, f"overlay-{lbl}", f"Overlay plot ({lbl}), drawn by rsm optimise --overlay: where every "
                       f"goal is met (white), {piece.result.document.get('overlay_goals_met_percent', 0):.0f}% of the "
                       f"plotted region: {study.rel(path)}.") if path is not None else None
        if f:
            blocks.append(f)
        pngs = [p for p in ([study.resolve(piece.result.plot, piece)] if piece is not None else []) if p is not None]
        for p in pngs:
            f = png_figure(p, f"opt-{lbl}-{p.stem}", f"Desirability D ({lbl}), drawn by rsm optimise: {study.rel(p)}.")
            if f:
                blocks.append(f)
        if piece is not None and not pngs and study.figures:
            png = study.safe(d_contour_png, piece, study, lbl, what=f"D contour ({lbl})")
            if png:
                blocks.append(Figure(f"opt-{lbl}-computed", f"Desirability D ({lbl}) computed by the report from the "
                                     "optimisation's goals and fitted models (rsm optimise wrote no PNG).", png))
            else:
                blocks.append(Paragraph(f"The optimisation ({lbl}) names no D contour PNG and none could be "
                                        "computed.", "missing"))
    return Section("optimisation", study.title("Desirability optimisation", "Tables 9 and 10"), tuple(blocks))
