"""Compare a fit with a paper's printed ANOVA tables, fit statistics and equations.

The printed figures are read from the reference files (rsm/data/PAPER/) and only compared
with, never used. A printed figure reproduces when our value, rounded or truncated to the
printed digits, equals it (or, for "<x", is below x). Figures that differ are marked as a
documented misprint (``PAPER_misprints.csv``, with the self-consistent value) or as differing.
"""
from __future__ import annotations

import math
from decimal import Decimal
from pathlib import Path

import pandas as pd

from ..io import write_text_atomic
from ..reference import find_misprint, read_table, reference_path
from ..terms import term_label

ANOVA_TABLES = {"bao2024": {"force_N": ("table7", "table7_anova_force.csv"),
                            "time_s": ("table8", "table8_anova_time.csv")}}
EQUATIONS = {"bao2024": {"force_N": "eq12", "time_s": "eq13"}}
SOURCE_NAMES = {"model": "Model", "residual": "Residual", "cor_total": "Cor Total",
                "lack_of_fit": "Lack of Fit", "pure_error": "Pure Error"}


def reproduces(printed: str, ours: float) -> bool:
    """True when ``ours`` matches the printed figure to its printed digits."""
    text = str(printed).strip()
    if text.startswith("<"):
        return ours < float(text[1:])
    if text.startswith(">"):
        return ours > float(text[1:])
    value = Decimal(text)
    decimals = max(0, -value.as_tuple().exponent)
    scale = 10**decimals
    rounded = round(ours * scale) / scale
    truncated = math.trunc(ours * scale) / scale
    tol = 1e-9 * max(1.0, abs(float(value)))
    return abs(rounded - float(value)) <= tol or abs(truncated - float(value)) <= tol


def _rel(printed: str, ours: float) -> float | None:
    try:
        p = float(str(printed).lstrip("<>"))
    except ValueError:
        return None
    return (ours - p) / abs(p) if p else None


def comparison_rows(result, paper: str = "bao2024") -> list[dict]:
    rows = []

    def add(table, response, source, quantity, printed, ours):
        if printed is None or (isinstance(printed, float) and math.isnan(printed)) or ours is None:
            return
        printed = str(printed)
        ok = reproduces(printed, ours)
        m = find_misprint(table, source, quantity, response, paper)
        status = "reproduces" if ok else ("misprint" if m is not None else "differs")
        rows.append({"table": table, "response": response, "source": source, "quantity": quantity,
                     "printed": printed, "ours": ours, "relative_difference": _rel(printed, ours), "status": status,
                     "note": "" if ok or m is None else f"{m.explanation} (found by {m.found_by})"})

    stats_table = read_table("fit_statistics.csv", paper).set_index("response")
    for response, (table, filename) in ANOVA_TABLES[paper].items():
        if response not in result.responses:
            continue
        r = result.responses[response]
        ours_rows = {row.source: row for row in r.anova}
        printed = pd.read_csv(Path(reference_path(filename, paper)), dtype=str)
        for prow in printed.itertuples():
            source = SOURCE_NAMES.get(prow.source, prow.source)
            orow = ours_rows.get(source)
            if orow is None:
                continue
            for q in ("sum_sq", "df", "mean_sq", "F", "p"):
                add(table, response, prow.source, q, getattr(prow, q), getattr(orow, q))
        if response in stats_table.index:
            prow = pd.read_csv(reference_path("fit_statistics.csv", paper),
                               dtype=str).set_index("response").loc[response]
            for q, printed_value in prow.items():
                add(table, response, "fit", q, printed_value, getattr(r.fit, q))
    equations = pd.read_csv(reference_path("equations_actual.csv", paper),
                            dtype=str).set_index("response")
    for response, table in EQUATIONS[paper].items():
        if response not in result.responses or response not in equations.index:
            continue
        r = result.responses[response]
        ours = {term_label(c.term, r.names): c.estimate for c in r.actual}
        for label, printed_value in equations.loc[response].items():
            add(table, response, label, "estimate", printed_value, ours.get(label))
    return rows


def compare_with_paper(result, paper: str = "bao2024") -> pd.DataFrame:
    return pd.DataFrame(comparison_rows(result, paper))


def write_comparison(frame: pd.DataFrame, report_dir, name: str) -> list[Path]:
    report_dir = Path(report_dir)
    counts = frame["status"].value_counts().to_dict()
    summary = ", ".join(f"{counts.get(k, 0)} {k}" for k in ("reproduces", "misprint", "differs"))
    shown = frame.assign(ours=frame["ours"].map(lambda v: f"{v:.6g}"),
                         relative_difference=frame["relative_difference"].map(
                             lambda v: "" if v is None or pd.isna(v) else f"{100 * v:+.3g}%"))
    md = "\n".join([f"# Our fit against the paper's printed values ({name})", "",
                    f"{len(frame)} printed figures: {summary}. A figure reproduces when our value rounded or "
                    "truncated to the printed digits equals it. A misprint is a printed figure that contradicts the "
                    "paper's own data or other printed figures; our self-consistent value is shown beside it.", "",
                    shown.to_markdown(index=False), ""])
    return [write_text_atomic(report_dir / f"{name}.md", md),
            write_text_atomic(report_dir / f"{name}.csv", frame.to_csv(index=False, float_format="%.10g"))]
