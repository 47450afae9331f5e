"""Residual diagnostics of each fit (four panels per response) and its Box–Cox recommendation."""
from __future__ import annotations

import numpy as np
import pandas as pd

from .. import plots
from ..bao2024 import label
from ..blocks import Figure, Paragraph, Section
from ..compare import FitSource, fit_sources
from ..context import ReportStudy
from ..load import finite
from ..table import fmt

ORDER = 50


def _box_cox_curve(study: ReportStudy, src: FitSource, response: str, n_rows: int):
    """ln(SS) against lambda: the profile ``rsm fit`` stored, else computed for the fitted model's
    terms on the fitted data when that file can be found and y > 0; None otherwise."""
    from ...fit.boxcox import ln_residual_ss
    from ...fit.model import load_models
    bc = src.response(response).get("box_cox")
    prof = bc.get("profile") if isinstance(bc, dict) else None
    if isinstance(prof, dict):
        lam = np.asarray([finite(v) if finite(v) is not None else np.nan for v in prof.get("lambda") or []], float)
        ln_ss = np.asarray([finite(v) if finite(v) is not None else np.nan
                            for v in prof.get("ln_residual_ss") or []], float)
        if len(lam) > 1 and len(lam) == len(ln_ss):
            return lam, ln_ss
    data_path = study.resolve(src.piece.data.get("data_path"), src.piece)
    if data_path is None:
        return None
    model = load_models(src.piece.path).get(response)
    frame = pd.read_csv(data_path)
    if model is None or response not in frame.columns:
        return None
    if "status" in frame.columns:
        frame = frame[frame["status"].astype(str) == "ok"]
    y = pd.to_numeric(frame[response], errors="coerce")
    frame = frame[np.isfinite(y)]
    y = y[np.isfinite(y)].to_numpy(float)
    if len(y) != n_rows or not np.all(y > 0):
        return None
    X = model.design_matrix(frame[model.factor_names].to_numpy(float))
    lambdas = np.linspace(-3, 3, 121)
    return lambdas, ln_residual_ss(y, X, lambdas)


def _diag_arrays(rows: list[dict]):
    def col(k):
        return np.array([finite(r.get(k)) if finite(r.get(k)) is not None else np.nan for r in rows], float)
    run = col("run")
    if np.isnan(run).all():
        run = np.arange(1, len(rows) + 1, dtype=float)
    ext = col("externally_studentized")
    if np.isnan(ext).all():
        ext = col("studentized")
    return run, col("actual"), col("predicted"), ext, col("cooks_distance")


def build(study: ReportStudy) -> Section:
    blocks: list = []
    sources = fit_sources(study.files)
    if not sources:
        blocks += study.missing("fit", "the fit of our runs")
        blocks += study.missing("paper_fit", "the refit of Table 6")
    for src in sources:
        for r in src.responses:
            resp = src.response(r)
            rows = [x for x in resp.get("diagnostics") or [] if isinstance(x, dict)]
            if not rows:
                blocks.append(Paragraph(f"{src.label}, {label(r)}: the fit file has no per-run diagnostics.",
                                        "missing"))
                continue
            if not study.figures:
                continue
            curve = study.safe(_box_cox_curve, study, src, r, len(rows), what="Box–Cox curve")
            arrays = _diag_arrays(rows)
            png = study.safe(plots.residual_diagnostics, *arrays, label(r), f"{label(r)} — {src.label}",
                             resp.get("box_cox") if isinstance(resp.get("box_cox"), dict) else None, curve,
                             what=f"residual plots {r}")
            if png:
                blocks.append(Figure(f"diag-{src.label}-{r}", f"Residual diagnostics of {label(r)}, {src.label}.",
                                     png, alt=f"residual diagnostics {r} {src.label}"))
            bc = resp.get("box_cox")
            if isinstance(bc, dict) and isinstance(bc.get("recommendation"), str):
                blocks.append(Paragraph(f"Box–Cox, {label(r)}, {src.label}: λ best {fmt(finite(bc.get('lambda_best')))}"
                                        f" (95% CI {fmt(finite(bc.get('ci_low')))} … {fmt(finite(bc.get('ci_high')))}),"
                                        f" current {fmt(finite(bc.get('lambda_current')))}: {bc['recommendation']}"))
    return Section("diagnostics", "Residual diagnostics", tuple(blocks))
