"""Response surfaces and contours of every fitted model, as in the paper's Figures 29-34."""
from __future__ import annotations

from itertools import combinations

import numpy as np

from .. import compare, plots
from ..bao2024 import PAPER_FIGURES, PAPER_FIGURES_AT_OPTIMUM, label, paper_table
from ..blocks import Figure, Section
from ..compare import fit_sources
from ..context import ReportStudy
from ..load import JsonPiece
from ..table import fmt

ORDER = 60


def _surface_png(model, pairs, fixed: dict[str, float], figure_names: dict, suptitle: str) -> bytes:
    names = model.factor_names
    grid_axes, titles = [], []
    for a, b in pairs:
        fa, fb = model.factors[names.index(a)], model.factors[names.index(b)]
        grid_axes.append((label(a), label(b), np.linspace(fa.low, fa.high, 25), np.linspace(fb.low, fb.high, 25)))
        others = ", ".join(f"{label(n)} = {fmt(fixed[n])}" for n in names if n not in (a, b))
        fig = figure_names.get((model.response, a, b))
        titles.append((f"like the paper's {fig}\n" if fig else "") + others)

    def predict(i, XX, YY):
        a, b = pairs[i]
        cols = []
        for n in names:
            cols.append(XX.ravel() if n == a else YY.ravel() if n == b else np.full(XX.size, fixed[n]))
        return model.predict(np.column_stack(cols)).reshape(XX.shape)

    return plots.response_surfaces(predict, grid_axes, label(model.response), titles, suptitle)


def _best_point(piece: JsonPiece | None, names: list[str]) -> dict[str, float] | None:
    sols = compare.solutions(piece)
    if not sols:
        return None
    pt = {n: compare.sol_factor(sols[0], n) for n in names}
    return pt if all(v is not None for v in pt.values()) else None


def build(study: ReportStudy) -> Section:
    from ...fit.model import load_models
    files = study.files
    blocks: list = []
    sources = fit_sources(files)
    if not sources:
        blocks += study.missing("fit", "the fit of our runs")
        blocks += study.missing("paper_fit", "the refit of Table 6")
    t10 = paper_table("table10_optimum.csv")
    for src in sources if study.figures else []:
        models = study.safe(load_models, src.piece.path, what=f"models of {src.label}") or {}
        opt_piece = files.paper_optimise if src.piece is files.paper_fit else files.optimise
        for r, model in models.items():
            names = model.factor_names
            pairs = list(combinations(names, 2))
            centre = {f.name: f.centre for f in model.factors}
            png = study.safe(_surface_png, model, pairs, centre, PAPER_FIGURES,
                             f"{label(r)} — {src.label}; the third factor at its centre", what=f"surfaces {r}")
            if png:
                blocks.append(Figure(f"surf-{src.label}-{r}",
                                     f"Response surfaces and contours of {label(r)} ({src.label}), the third factor "
                                     "at the centre of its range (the paper's text says only that it is 'not in "
                                     "effect').", png))
            opt = _best_point(opt_piece, names)
            where = "the best desirability solution"
            if opt is None and t10 is not None and all(n in t10.columns for n in names):
                opt = {n: float(t10.iloc[0][n]) for n in names}
                where = "Table 10's point (no optimisation of this fit)"
            at_opt = [p for p in pairs if (r,) + p in PAPER_FIGURES_AT_OPTIMUM]
            if opt is not None and at_opt:
                png = study.safe(_surface_png, model, at_opt, opt, PAPER_FIGURES_AT_OPTIMUM,
                                 f"{label(r)} — {src.label}; the third factor at {where}",
                                 what=f"surfaces at optimum {r}")
                if png:
                    blocks.append(Figure(f"surf-opt-{src.label}-{r}",
                                         f"{label(r)} ({src.label}) with the third factor at {where}, "
                                         "as in the paper's Figures 33–34.", png))
    return Section("surfaces", "Response surfaces (Figures 29–34)", tuple(blocks))
