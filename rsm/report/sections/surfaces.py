"""Response surfaces and contours of every fitted model, as in the paper's Figures 29-34."""
from __future__ import annotations

from itertools import combinations

import numpy as np

from ...format import number
from .. import compare, plots
from ..bao2024 import PAPER_FIGURES, PAPER_FIGURES_AT_OPTIMUM, label, paper_table
from ..blocks import Figure, Section
from ..context import ReportStudy
from ..load import JsonPiece

ORDER = 60


def _surface_png(model, pairs, fixed: dict[str, float], figure_names: dict, suptitle: str) -> bytes:
    names = model.factor_names
    grid_axes, titles = [], []
    for a, b in pairs:
        fa, fb = model.factors[names.index(a)], model.factors[names.index(b)]
        grid_axes.append((label(a), label(b), np.linspace(fa.low, fa.high, 25), np.linspace(fb.low, fb.high, 25)))
        others = ", ".join(f"{label(n)} = {number(fixed[n])}" for n in names if n not in (a, b))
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


def _perturbation_png(model, reference: dict[str, float], title: str) -> bytes:
    """Each factor swept over its range (coded -1 ... +1 about the reference), the others held."""
    dev = np.linspace(-1.0, 1.0, 41)
    curves = []
    for f in model.factors:
        x = np.array([[reference[g.name] for g in model.factors]] * len(dev), dtype=float)
        x[:, model.factor_names.index(f.name)] = f.decode(np.clip(f.code(reference[f.name]) + dev, -1.0, 1.0))
        curves.append((label(f.name), dev, model.predict(x)))
    return plots.perturbation(curves, label(model.response), title)


def _others_text(names: list[str], where: str) -> str:
    """'the third factor at its centre' (three factors), 'the other factors at ...' (more), '' (two)."""
    if len(names) <= 2:
        return ""
    return f"the third factor at {where}" if len(names) == 3 else f"the other factors at {where}"


def build(study: ReportStudy) -> Section:
    files = study.files
    blocks: list = []
    sources = study.fit_sources()
    if not sources:
        blocks += study.missing("fit", "the fit of our runs")
        if study.paper:
            blocks += study.missing("paper_fit", "the refit of Table 6")
    figure_names = PAPER_FIGURES if study.paper else {}
    t10 = paper_table("table10_optimum.csv") if study.paper else None
    for src in sources if study.figures else []:
        models = src.fit.models
        opt_piece = files.paper_optimise if src.piece is files.paper_fit else files.optimise
        for r, model in models.items():
            names = model.factor_names
            pairs = list(combinations(names, 2))
            centre = {f.name: f.centre for f in model.factors}
            others = _others_text(names, "its centre" if len(names) == 3 else "their centres")
            png = study.safe(_surface_png, model, pairs, centre, figure_names,
                             f"{label(r)} — {src.label}" + (f"; {others}" if others else ""), what=f"surfaces {r}")
            if png:
                caption = f"Response surfaces and contours of {label(r)} ({src.label})"
                if others:
                    caption += ", " + _others_text(names, "the centre of its range" if len(names) == 3
                                                   else "the centres of their ranges")
                if study.paper:
                    caption += " (the paper's text says only that it is 'not in effect')"
                blocks.append(Figure(f"surf-{src.label}-{r}", caption + ".", png))
            if len(names) > 2:   # with two factors the surfaces show it all
                png = study.safe(_perturbation_png, model, centre, f"{label(r)} — {src.label}; reference: the centre",
                                 what=f"perturbation {r}")
                if png:
                    blocks.append(Figure(f"perturb-{src.label}-{r}",
                                         f"Perturbation plot of {label(r)} ({src.label}): each factor swept over "
                                         "its range through the centre, the others held there.", png))
            opt = _best_point(opt_piece, names)
            where = "the best desirability solution"
            if opt is None and t10 is not None and all(n in t10.columns for n in names):
                opt = {n: float(t10.iloc[0][n]) for n in names}
                where = "Table 10's point (no optimisation of this fit)"
            at_opt = ([p for p in pairs if (r,) + p in PAPER_FIGURES_AT_OPTIMUM] if study.paper
                      else pairs if len(names) > 2 else [])
            if opt is not None and at_opt:
                others = _others_text(names, where)
                png = study.safe(_surface_png, model, at_opt, opt, PAPER_FIGURES_AT_OPTIMUM if study.paper else {},
                                 f"{label(r)} — {src.label}; {others}", what=f"surfaces at optimum {r}")
                if png:
                    blocks.append(Figure(f"surf-opt-{src.label}-{r}",
                                         f"{label(r)} ({src.label}) with {others}"
                                         + (", as in the paper's Figures 33–34." if study.paper else "."), png))
    return Section("surfaces", study.title("Response surfaces", "Figures 29–34"), tuple(blocks))
