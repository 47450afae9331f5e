"""The study's own tables, for a report that does not set the study beside the paper
(:mod:`rsm.report.scope`): its runs, and each fit's ANOVA, statistics, coefficients and canonical
analysis as the fit's result object gives them (``ResponseFit.to_frame``), with the report's
labels; and, in either kind of report, what the paper prints nothing to compare with (the Fit
Summary of ``rsm fit --fit-summary``)."""
from __future__ import annotations

import pandas as pd

from ..format import STAT_LABELS, p_value
from .bao2024 import label
from .blocks import Paragraph, Table
from .compare import FitSource, frame_table, runs_rows
from .load import Study


def runs_table(study: Study, rel) -> Table | None:
    """Every run of the results file (else the design, not run yet), all columns but the run key."""
    piece = study.results if study.results is not None else study.design
    if piece is None:
        return None
    frame = piece.frame
    cols = [c for c in frame.columns if c != "run_key"]
    notes = []
    if piece is study.results and "status" in frame.columns:
        counts = frame["status"].astype(str).value_counts()
        notes.append("Statuses: " + ", ".join(f"{k} {int(v)}" for k, v in counts.items()) + ".")
    what = "Runs and responses" if piece is study.results else "Design (no results yet: run `rsm run`)"
    return Table(f"{what} ({rel(piece.path)})", tuple(cols), runs_rows(frame, cols, range(len(frame))),
                 notes=tuple(notes), key="runs")


def anova_table(src: FitSource, response: str) -> Table:
    """Design-Expert's ANOVA of one response: Type III sums of squares in coded units."""
    r = src.response(response)
    frame = r.to_frame("anova")
    frame = pd.DataFrame({"source": frame["source"], "df": frame["df"], "sum of squares": frame["sum_sq"],
                          "mean square": frame["mean_sq"], "F": frame["F"],
                          "p": [p_value(v, missing="") for v in frame["p"]], "": frame["mark"]})
    t = frame_table(frame, f"ANOVA for {label(response)} ({src.label}; Type III sums of squares, coded factors)",
                    f"anova-{response}")
    return Table(t.title, t.columns, t.rows, notes=("Marks: * p < 0.05, ** p < 0.01, *** p < 0.001.",), key=t.key)


def fit_statistics_table(src: FitSource, response: str) -> Table:
    frame = src.response(response).to_frame("fit")
    return frame_table(frame[["statistic", "value"]], f"Fit statistics for {label(response)} ({src.label})",
                       f"fitstats-{response}")


def coefficient_table(src: FitSource, response: str, units: str) -> Table:
    """Coefficients in ``units`` ("actual" or "coded") with standard errors, 95% intervals and VIF."""
    frame = src.response(response).to_frame(f"coefficients_{units}")
    frame = frame.rename(columns={"se": "s.e.", "ci_low": "95% CI low", "ci_high": "95% CI high", "vif": "VIF"})
    where = "actual units" if units == "actual" else "coded units (−1 … +1)"
    return frame_table(frame, f"Coefficients of {label(response)} in {where} ({src.label})",
                       f"{'coef' if units == 'actual' else 'coded'}-{response}")


def canonical_table(src: FitSource, response: str) -> Table | None:
    """The stationary point and eigenvectors of a second-order model; None for another model."""
    r = src.response(response)
    if r.canonical is None:
        return None
    frame = r.to_frame("canonical")
    nature = getattr(r.canonical, "nature", None)
    t = frame_table(frame, f"Canonical analysis of {label(response)} ({src.label})", f"canonical-{response}")
    return Table(t.title, t.columns, t.rows, notes=(f"Nature: {nature}.",) if nature else (), key=t.key)


def responses_of(sources: list[FitSource]) -> list[str]:
    out: list[str] = []
    for s in sources:
        out += [r for r in s.responses if r not in out]
    return out



def fit_summary_blocks(src: FitSource, response: str) -> list:
    """The Fit Summary of one response (``rsm fit --fit-summary``): the sequential sums of squares,
    the lack of fit (when points are replicated), the model statistics and the suggestion; [] when
    the fit was made without it."""
    summary = src.fit.summaries.get(response)
    if summary is None:
        return []
    out = []
    for table, what in (("sequential", "sequential model sums of squares (Type I)"), ("lack_of_fit", "lack of fit"),
                        ("statistics", "model statistics")):
        if table == "lack_of_fit" and not summary.pure_error_df:
            continue
        frame = summary.to_frame(table)
        if "p" in frame.columns:
            frame = frame.assign(p=[p_value(v, missing="") for v in frame["p"]])
        frame = frame.rename(columns={"sum_sq": "sum of squares", "mean_sq": "mean square", "note": "", **STAT_LABELS})
        out.append(frame_table(frame, f"Fit summary of {label(response)} ({src.label}): {what}",
                               f"fit-summary-{table}-{response}-{src.label}"))
    suggested = suggested_text(summary)
    fitted = src.fit.order_of(response)
    out.append(Paragraph(f"Fit summary of {label(response)} ({src.label}): suggested {suggested}"
                         + ("" if summary.suggested == fitted else f", where the fit is {fitted}")
                         + f". {summary.reason}."))
    return out


def suggested_text(summary) -> str:
    """'the 2FI model', 'the quadratic model' or 'the mean' (no factor terms)."""
    from ..fit.summary import ORDER_LABELS
    return "the mean" if summary.suggested == "mean" else f"the {ORDER_LABELS[summary.suggested]} model"
