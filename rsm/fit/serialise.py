"""FitResult -> the JSON form ``rsm fit --json`` writes (see README for the schema)."""
from __future__ import annotations

from .. import __version__
from ..format import finite
from ..terms import term_to_dict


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
                    "profile": {"lambda": [float(v) for v in bc.lambdas[::10]],
                                "ln_residual_ss": [finite(v) for v in bc.ln_rss[::10]]}},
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
                                if name in result.paths else {})}
                      for name, r in result.responses.items()},
    }


__all__ = ["fit_result_to_dict", "response_to_dict", "canonical_to_dict", "path_to_dict"]
