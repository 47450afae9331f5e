"""Residual diagnostics of each fit (four panels per response) and its Box–Cox recommendation."""
from __future__ import annotations

import numpy as np
import pandas as pd

from ...format import finite, number
from .. import plots
from ..bao2024 import label
from ..blocks import Figure, Paragraph, Section
from ..compare import FitSource
from ..context import ReportStudy

ORDER = 50


def _box_cox_curve(study: ReportStudy, src: FitSource, response: str):
    """ln(SS) against lambda: the profile ``rsm fit`` stored, else computed for the fitted model's
    terms on the fitted data when that file can be found and y > 0; None otherwise."""
    from ...fit.boxcox import ln_residual_ss
    r = src.response(response)
    bc = r.box_cox
    if len(bc.lambdas) > 1 and len(bc.lambdas) == len(bc.ln_rss):
        return bc.lambdas, bc.ln_rss
    data_path = study.resolve(src.fit.data_path, src.piece)
    if data_path is None:
        return None
    frame = pd.read_csv(data_path)
    if response not in frame.columns:
        return None
    if "status" in frame.columns:
        frame = frame[frame["status"].astype(str) == "ok"]
    y = pd.to_numeric(frame[response], errors="coerce")
    frame = frame[np.isfinite(y)]
    y = y[np.isfinite(y)].to_numpy(float)
    if len(y) != len(r.diagnostics.actual) or not np.all(y > 0):
        return None
    X = r.model.design_matrix(frame[r.model.factor_names].to_numpy(float))
    lambdas = np.linspace(-3, 3, 121)
    return lambdas, ln_residual_ss(y, X, lambdas)


def build(study: ReportStudy) -> Section:
    blocks: list = []
    sources = study.fit_sources()
    if not sources:
        blocks += study.missing("fit", "the fit of our runs")
        if study.paper:
            blocks += study.missing("paper_fit", "the refit of Table 6")
    for src in sources:
        for r in src.responses:
            resp = src.response(r)
            d = resp.diagnostics
            if len(d.actual) == 0:
                blocks.append(Paragraph(f"{src.label}, {label(r)}: the fit file has no per-run diagnostics.",
                                        "missing"))
                continue
            if not study.figures:
                continue
            bc = resp.box_cox
            curve = study.safe(_box_cox_curve, study, src, r, what="Box–Cox curve")
            arrays = (np.arange(1, len(d.actual) + 1, dtype=float), d.actual, d.predicted, d.externally_studentized,
                      d.cooks_distance)
            marks = {"lambda_best": bc.lambda_best, "ci_low": bc.ci_low, "ci_high": bc.ci_high,
                     "lambda_current": bc.lambda_current, "recommendation": bc.recommendation}
            png = study.safe(plots.residual_diagnostics, *arrays, label(r), f"{label(r)} — {src.label}", marks, curve,
                             what=f"residual plots {r}")
            if png:
                blocks.append(Figure(f"diag-{src.label}-{r}", f"Residual diagnostics of {label(r)}, {src.label}.",
                                     png, alt=f"residual diagnostics {r} {src.label}"))
            blocks.append(Paragraph(f"Box–Cox, {label(r)}, {src.label}: λ best {number(finite(bc.lambda_best))}"
                                    f" (95% CI {number(finite(bc.ci_low))} … {number(finite(bc.ci_high))}),"
                                    f" current {number(finite(bc.lambda_current))}: {bc.recommendation}"))
    return Section("diagnostics", "Residual diagnostics", tuple(blocks))
