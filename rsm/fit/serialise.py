"""FitResult <-> the JSON form ``rsm fit --json`` writes (see README for the schema)."""
from __future__ import annotations

import numpy as np

from .. import __version__
from ..factors import factors_from_dicts
from ..format import finite, float_or_nan
from ..terms import term_from_dict, term_to_dict


def _coef_rows(coefs, names):
    return [{"term": term_to_dict(c.term, names), "estimate": finite(c.estimate), "se": finite(c.se),
             "ci_low": finite(c.ci_low), "ci_high": finite(c.ci_high), "vif": finite(c.vif)} for c in coefs]


def response_to_dict(r) -> dict:
    names = r.names
    d = r.diagnostics
    bc = r.box_cox
    return {
        "anova": [{"source": row.source, "term": None if row.term is None else term_to_dict(row.term, names),
                   "sum_sq": finite(row.sum_sq), "df": int(row.df), "mean_sq": finite(row.mean_sq), "F": finite(row.F),
                   "p": finite(row.p), "significant": row.significant} for row in r.anova],
        "fit": {k: finite(v) for k, v in vars(r.fit).items()},
        "coefficients": {"coded": _coef_rows(r.coded, names), "actual": _coef_rows(r.actual, names)},
        "equation": {"coded": r.equation("coded"), "actual": r.equation("actual")},
        "diagnostics": [
            {"run": i + 1, "actual": finite(d.actual[i]), "predicted": finite(d.predicted[i]),
             "residual": finite(d.residual[i]), "leverage": finite(d.leverage[i]), "studentized": finite(d.studentized[i]),
             "externally_studentized": finite(d.externally_studentized[i]),
             "cooks_distance": finite(d.cooks_distance[i]), "dffits": finite(d.dffits[i])}
            for i in range(len(d.actual))],
        "box_cox": {"lambda_best": finite(bc.lambda_best), "ci_low": finite(bc.ci_low), "ci_high": finite(bc.ci_high),
                    "lambda_current": finite(bc.lambda_current), "recommended": bool(bc.recommended),
                    "recommendation": bc.recommendation,
                    "profile": {"lambda": [float(v) for v in bc.lambdas[::bc.profile_step]],
                                "ln_residual_ss": [finite(v) for v in bc.ln_rss[::bc.profile_step]]}},
        "model": r.model.to_dict(),
        "scale": r.model.scale,   # "logit": anova, coefficients and diagnostics are on the logit scale
        **({"blocks": blocks_to_dict(r.blocks)} if r.blocks is not None else {}),
        **({"canonical": canonical_to_dict(r.canonical, names)} if r.canonical is not None else {}),
    }


def blocks_to_dict(b) -> dict:
    return {"column": b.column, "coding": "sum-to-zero (coefficients and the stored model are the average block's)",
            "sum_sq": finite(b.sum_sq), "df": int(b.df),
            "effects": [{"level": lev, "effect": finite(e), "se": finite(s)}
                        for lev, e, s in zip(b.levels, b.effects, b.se)]}


def canonical_to_dict(c, names) -> dict:
    return {"stationary_point": {"coded": dict(zip(names, map(finite, c.stationary_coded))),
                                 "actual": dict(zip(names, map(finite, c.stationary_actual)))},
            "predicted": finite(c.predicted),
            "eigenvalues": [finite(v) for v in c.eigenvalues],
            "eigenvectors": [dict(zip(names, map(finite, c.eigenvectors[:, j]))) for j in range(c.eigenvectors.shape[1])],
            "nature": c.nature, "ridge_tol": c.ridge_tol,
            "inside_design_region": c.inside_region, "distance_coded": finite(c.distance_coded),
            "units": "coded factors (-1 to +1 over each factor's range) unless 'actual'; eigenvalues per coded unit^2"}


def path_to_dict(points, names, direction) -> dict:
    return {"direction": direction, "points": [
        {"distance_coded": finite(p.distance_coded), "coded": dict(zip(names, map(finite, p.coded))),
         "actual": dict(zip(names, map(finite, p.actual))), "predicted": finite(p.predicted)} for p in points]}


def fit_result_to_dict(result) -> dict:
    return {
        "rsm_version": __version__,
        **result.extra,
        "data_path": result.data_path,
        "model_order": result.model_order,
        "reduced": result.reduced,
        "factors": [f.to_dict() for f in result.factors],
        **({"block_column": result.block_column} if result.block_column else {}),
        "responses": {name: {**response_to_dict(r),
                             **({"path": path_to_dict(result.paths[name][1], r.names, result.paths[name][0])}
                                if name in result.paths else {}),
                             **({"fit_summary": result.summaries[name].to_dict()} if name in result.summaries else {}),
                             **({"model_order": result.orders[name]} if name in result.orders else {})}
                      for name, r in result.responses.items()},
    }


def _array(values) -> np.ndarray:
    return np.array([float_or_nan(v) for v in values], dtype=float)


def _coefficients_from(rows, names):
    from .ols import Coefficient
    return tuple(Coefficient(term_from_dict(c["term"], names), float_or_nan(c["estimate"]), float_or_nan(c["se"]),
                             float_or_nan(c["ci_low"]), float_or_nan(c["ci_high"]), finite(c.get("vif"))) for c in rows)


def response_from_dict(name: str, factors, d: dict):
    """One response's fit read back from its JSON form. The statsmodels results are not stored:
    ``results`` is None; the Box-Cox profile is the stored one (every 10th lambda)."""
    from .canonical import Canonical
    from .model import FittedModel
    from .ols import AnovaRow, BlockEffects, BoxCox, FitStatistics, ResponseFit, RunDiagnostics

    names = [f.name for f in factors]
    model = FittedModel.from_dict(name, list(factors), d["model"])
    anova = tuple(AnovaRow(str(r["source"]), None if r.get("term") is None else term_from_dict(r["term"], names),
                           float_or_nan(r["sum_sq"]), int(r["df"]), finite(r.get("mean_sq")), finite(r.get("F")),
                           finite(r.get("p"))) for r in d["anova"])
    fields = ("std_dev", "mean", "cv_percent", "r2", "adj_r2", "pred_r2", "press", "adeq_precision")
    stats = FitStatistics(**{k: float_or_nan(d["fit"].get(k)) for k in fields})
    runs = d["diagnostics"]
    diag = RunDiagnostics(*(_array(r[k] for r in runs) for k in ("actual", "predicted", "residual", "leverage",
                                                                    "studentized", "externally_studentized",
                                                                    "cooks_distance", "dffits")))
    bc = d["box_cox"]
    prof = bc.get("profile") or {}
    box = BoxCox(_array(prof.get("lambda") or ()), _array(prof.get("ln_residual_ss") or ()), float_or_nan(bc["lambda_best"]),
                 float_or_nan(bc["ci_low"]), float_or_nan(bc["ci_high"]), float_or_nan(bc["lambda_current"]), bool(bc["recommended"]),
                 str(bc["recommendation"]), profile_step=1)
    blocks = None
    if isinstance(d.get("blocks"), dict):
        b = d["blocks"]
        blocks = BlockEffects(str(b["column"]), tuple(str(e["level"]) for e in b["effects"]),
                              _array(e["effect"] for e in b["effects"]), _array(e["se"] for e in b["effects"]),
                              float_or_nan(b["sum_sq"]), int(b["df"]))
    canonical = None
    if isinstance(d.get("canonical"), dict):
        c = d["canonical"]
        sp = c["stationary_point"]
        canonical = Canonical(_array(sp["coded"][n] for n in names), _array(sp["actual"][n] for n in names),
                              float_or_nan(c["predicted"]), _array(c["eigenvalues"]),
                              np.column_stack([_array(v[n] for n in names) for v in c["eigenvectors"]]),
                              str(c["nature"]), bool(c["inside_design_region"]), float_or_nan(c["distance_coded"]),
                              float(c["ridge_tol"]))
    return ResponseFit(name, tuple(factors), model.terms, model, anova, stats,
                       _coefficients_from(d["coefficients"]["coded"], names),
                       _coefficients_from(d["coefficients"]["actual"], names), diag, box, None, blocks, canonical)


def path_from_dict(d: dict, names) -> tuple[str, list]:
    from .canonical import PathPoint
    return str(d["direction"]), [PathPoint(float_or_nan(p["distance_coded"]), _array(p["coded"][n] for n in names),
                                           _array(p["actual"][n] for n in names), float_or_nan(p["predicted"]))
                                 for p in d["points"]]


FIT_KEYS = ("rsm_version", "data_path", "model_order", "reduced", "factors", "block_column", "responses")


def fit_result_from_dict(d: dict):
    """A :class:`~rsm.fit.FitResult` from the JSON form (``rsm fit --json``); the keys the CLI adds
    (command, ...) go to ``extra``. A missing key or a value of the wrong type raises
    KeyError, TypeError or ValueError."""
    from . import FitResult

    factors = tuple(factors_from_dicts(d["factors"]))
    names = [f.name for f in factors]
    responses = {name: response_from_dict(name, factors, body) for name, body in d["responses"].items()}
    paths = {name: path_from_dict(body["path"], names) for name, body in d["responses"].items()
             if isinstance(body.get("path"), dict)}
    from .summary import FitSummary
    summaries = {name: FitSummary.from_dict(name, body["fit_summary"]) for name, body in d["responses"].items()
                 if isinstance(body.get("fit_summary"), dict)}
    orders = {name: str(body["model_order"]) for name, body in d["responses"].items() if "model_order" in body}
    extra = {k: v for k, v in d.items() if k not in FIT_KEYS}
    return FitResult(factors, str(d["model_order"]), bool(d["reduced"]), responses, d.get("data_path"),
                     d.get("block_column"), extra, paths, summaries, orders)


__all__ = ["fit_result_to_dict", "fit_result_from_dict", "response_to_dict", "response_from_dict",
           "canonical_to_dict", "path_to_dict"]
