"""Report tables of a fit as DataFrames, and their Markdown and CSV files."""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from ..format import STAT_LABELS, frame_markdown, p_value
from ..io import write_text_atomic


def _mark(row):
    if row.p is None:
        return ""
    if row.source == "Lack of Fit":
        return "significant" if row.p < 0.05 else "not significant"
    return "***" if row.p < 0.001 else "**" if row.p < 0.01 else "*" if row.p < 0.05 else ""


def anova_frame(r) -> pd.DataFrame:
    return pd.DataFrame([{"source": row.source, "sum_sq": row.sum_sq, "df": row.df, "mean_sq": row.mean_sq,
                          "F": row.F, "p": row.p, "p_text": p_value(row.p, missing=""), "mark": _mark(row)} for row in r.anova])


def fit_stats_frame(r) -> pd.DataFrame:
    return pd.DataFrame([{"statistic": STAT_LABELS[k], "key": k, "value": v} for k, v in vars(r.fit).items()])


def coefficients_frame(r, units: str) -> pd.DataFrame:
    coefs = r.coded if units == "coded" else r.actual
    return pd.DataFrame([{"term": r.label(c.term), "estimate": c.estimate, "se": c.se, "ci_low": c.ci_low,
                          "ci_high": c.ci_high, "vif": c.vif} for c in coefs])


def diagnostics_frame(r) -> pd.DataFrame:
    d = r.diagnostics
    return pd.DataFrame({"run": range(1, len(d.actual) + 1), "actual": d.actual, "predicted": d.predicted,
                         "residual": d.residual, "leverage": d.leverage, "studentized": d.studentized,
                         "externally_studentized": d.externally_studentized, "cooks_distance": d.cooks_distance,
                         "dffits": d.dffits})


def blocks_frame(r) -> pd.DataFrame:
    b = r.blocks
    return pd.DataFrame({"block": list(b.levels), "effect": b.effects, "se": b.se})


def canonical_frame(r) -> pd.DataFrame:
    c = r.canonical
    rows = [{"quantity": "stationary point (coded)", **dict(zip(r.names, c.stationary_coded))},
            {"quantity": "stationary point (actual)", **dict(zip(r.names, c.stationary_actual))}]
    for j, lam in enumerate(c.eigenvalues):
        rows.append({"quantity": f"eigenvector {j + 1} (eigenvalue {lam:.6g})", **dict(zip(r.names, c.eigenvectors[:, j]))})
    return pd.DataFrame(rows)


def canonical_lines(r) -> list[str]:
    c = r.canonical
    if c is None:
        return []
    where = "inside" if c.inside_region else "outside"
    return ["### Canonical analysis (coded factors)", "", _md(canonical_frame(r)), "",
            f"Predicted at the stationary point: {c.predicted:.6g}. Nature: **{c.nature}** (eigenvalues "
            + ", ".join(f"{v:.6g}" for v in c.eigenvalues)
            + f"; an eigenvalue within {c.ridge_tol:g} of the largest in size counts as zero, a ridge). "
            f"The point lies {where} the factor ranges (coded distance {c.distance_coded:.4g} from the centre).", ""]


def block_lines(r) -> list[str]:
    if r.blocks is None:
        return []
    return [f"### Block effects ({r.blocks.column}, sum-to-zero: shifts from the average block)", "",
            _md(blocks_frame(r)), "",
            "The Block row of the ANOVA is the blocks' SS entered first; as in Design-Expert it has no F test "
            "(blocks restrict randomisation). Coefficients, equations and predictions are the average block's; "
            "R² and its adjusted and predicted forms are over the total after blocks.", ""]


def path_lines(points, names, direction) -> list[str]:
    frame = pd.DataFrame([{"distance (coded)": p.distance_coded,
                           **{f"{n} (coded)": v for n, v in zip(names, p.coded)},
                           **dict(zip(names, p.actual)), "predicted": p.predicted} for p in points])
    return [f"### Path of steepest {direction}", "", _md(frame), ""]


def _md(df: pd.DataFrame, floatfmt: str = ".6g") -> str:
    return frame_markdown(df, floatfmt)


def markdown_report(result, title: str) -> str:
    lines = [f"# {title}", "", f"Data: `{result.data_path}`; model: {result.model_order}"
             + (" (reduced by backward elimination, hierarchical)" if result.reduced else "")
             + "; factors coded to [-1, +1] over: "
             + ", ".join(f"{f.name} {f.low:g} to {f.high:g}" for f in result.factors) + ".", ""]
    for name, r in result.responses.items():
        lines += [f"## {name}", ""] + ([f"Model: {result.order_of(name)}.", ""] if result.orders else [])
        if name in result.summaries:
            lines += fit_summary_lines(result.summaries[name], result.order_of(name))
        lines += ["### ANOVA (Type III partial sums of squares, coded factors)", "",
                  _md(anova_frame(r).drop(columns=["p"]).rename(columns={"p_text": "p"})), "",
                  "Marks: * p < 0.05, ** p < 0.01, *** p < 0.001.", "", "### Fit statistics", "",
                  _md(fit_stats_frame(r).drop(columns=["key"]), ".4f"), "",
                  "### Coefficients (coded factors)", "", _md(coefficients_frame(r, "coded")), "",
                  "### Coefficients (actual factors)", "", _md(coefficients_frame(r, "actual")), "",
                  "### Equations", "", f"    {r.equation('coded')}", "", f"    {r.equation('actual')}", "",
                  "### Box-Cox", "", r.box_cox.recommendation, ""]
        lines += block_lines(r) + canonical_lines(r)
        if name in getattr(result, "paths", {}):
            direction, points = result.paths[name]
            lines += path_lines(points, r.names, direction)
    return "\n".join(lines)


def fit_summary_lines(summary, fitted_order: str) -> list[str]:
    """The Fit Summary's three tables and its suggestion, as Markdown lines."""
    def table(kind):
        frame = summary.to_frame(kind)
        if "p" in frame.columns:
            frame = frame.assign(p=[p_value(v, missing="") for v in frame["p"]])
        return _md(frame, ".4g")
    from .summary import ORDER_LABELS

    fitted = "" if summary.suggested == fitted_order else f"; the model fitted below is {fitted_order}"
    lack = (["Lack of fit:", "", table("lack_of_fit")] if summary.pure_error_df else
            ["Lack of fit: no test, since no point is replicated (pure error needs runs repeated at a point)."])
    return ["### Fit summary: which order the data support (Design-Expert's)", "",
            "Sequential model sums of squares (Type I; each F against the larger model's residual):", "",
            table("sequential"), "", *lack, "", "Model statistics:", "", table("statistics"), "",
            ("Suggested: **the mean** (no factor terms" if summary.suggested == "mean" else
             f"Suggested: **{ORDER_LABELS[summary.suggested]}** (`--model {summary.suggested}`")
            + f"{fitted}). {summary.reason}.", ""]


def write_reports(result, report_dir: str | Path, name: str = "fit", title: str | None = None) -> list[Path]:
    """Markdown report ``NAME.md`` and per-response CSV tables ``NAME_RESPONSE_{anova,fit,...}.csv``."""
    report_dir = Path(report_dir)
    written = [write_text_atomic(report_dir / f"{name}.md", markdown_report(result, title or f"Fit: {name}"))]
    for resp, r in result.responses.items():
        for kind, frame in ((("anova", anova_frame(r)), ("fit", fit_stats_frame(r)),
                            ("coefficients_coded", coefficients_frame(r, "coded")),
                            ("coefficients_actual", coefficients_frame(r, "actual")),
                            ("diagnostics", diagnostics_frame(r)))
                           + ((("blocks", blocks_frame(r)),) if r.blocks is not None else ())
                           + ((("canonical", canonical_frame(r)),) if r.canonical is not None else ())
                           + tuple((f"fit_summary_{t}", result.summaries[resp].to_frame(t))
                                   for t in (result.summaries[resp].TABLES if resp in result.summaries else ()))):
            written.append(write_text_atomic(report_dir / f"{name}_{resp}_{kind}.csv",
                                             frame.to_csv(index=False, float_format="%.10g")))
    return written
