"""Where the paper's printed values are known to be wrong, so the report can mark them.

Two sources: the misprints listed in rsm/data/bao2024/bao2024_misprints.csv (each with the
check that exposes it; the report shows the self-consistent value next to the printed one),
and a consistency check of a printed ANOVA table against its own numbers
(mean square = SS/df, F = MS/MS_residual, p = P(F_{df, df_res} > F), Cor Total = Model + Residual).
No value of the paper is typed here: the notes say what is inconsistent, the numbers in the
report come from the reference files and the fits.
"""
from __future__ import annotations

import pandas as pd
from scipy import stats

from ..format import finite
from ..reference import find_misprint

def listed(table: str, source: str, quantity: str, response: str | None = None) -> str:
    """The note of the misprint listed for the paper's ``table`` ('table7', 'eq12', 'table10') at
    row ``source`` and column ``quantity`` (see rsm.reference.find_misprint), or ''."""
    m = find_misprint(table, source, quantity, response)
    return f"misprint: {m.explanation}" if m is not None else ""


def _bound(text) -> tuple[str, float] | None:
    """'<0.0001' -> ('<', 0.0001)."""
    if isinstance(text, str):
        t = text.strip()
        for op in ("<=", ">=", "<", ">"):
            if t.startswith(op):
                try:
                    return op, float(t[len(op):])
                except ValueError:
                    return None
    return None


def anova_inconsistencies(table: pd.DataFrame, rel_tol: float = 0.05) -> dict[tuple[str, str], str]:
    """Cells of a printed ANOVA table (columns source,sum_sq,df,mean_sq,F,p) that contradict
    the table's own numbers. ``rel_tol`` allows for rounding of the printed values."""
    out: dict[tuple[str, str], str] = {}
    rows = {str(r["source"]): r for _, r in table.iterrows()}
    resid = rows.get("residual")
    ms_res = finite(resid["mean_sq"]) if resid is not None else None
    df_res = finite(resid["df"]) if resid is not None else None
    for source, r in rows.items():
        ss, df, ms, f_val = finite(r.get("sum_sq")), finite(r.get("df")), finite(r.get("mean_sq")), finite(r.get("F"))
        if ss is not None and df and ms is not None and abs(ms - ss / df) > rel_tol * abs(ss / df):
            out[(source, "mean_sq")] = "inconsistent: mean square is not SS/df in the printed table"
        if source in ("residual", "cor_total") or ms_res is None or not df_res or ms is None or not df:
            continue
        f_expected = ms / ms_res
        if f_val is not None and abs(f_val - f_expected) > rel_tol * abs(f_expected):
            out[(source, "F")] = (f"inconsistent: F is not MS / MS(residual) in the printed table "
                                  f"(the printed MS give {f_expected:.3g})")
        p_expected = float(stats.f.sf(f_expected, df, df_res))
        p_text = r.get("p")
        bound = _bound(p_text)
        if bound is not None:
            op, b = bound
            if (op.startswith("<") and p_expected > b * (1 + rel_tol)) or (op.startswith(">") and p_expected < b):
                out[(source, "p")] = (f"inconsistent: p does not follow from the printed MS ratio "
                                      f"(which gives p = {p_expected:.2g})")
        else:
            p_val = finite(p_text)
            if p_val is not None and abs(p_val - p_expected) > max(0.01, 0.1 * p_expected):
                out[(source, "p")] = (f"inconsistent: p does not follow from the printed MS ratio "
                                      f"(which gives p = {p_expected:.2g})")
    model, total = rows.get("model"), rows.get("cor_total")
    if model is not None and resid is not None and total is not None:
        ss_m, ss_r, ss_t = finite(model["sum_sq"]), finite(resid["sum_sq"]), finite(total["sum_sq"])
        if None not in (ss_m, ss_r, ss_t) and abs(ss_t - (ss_m + ss_r)) > rel_tol * (ss_m + ss_r):
            out[("cor_total", "sum_sq")] = "inconsistent: Cor Total is not Model + Residual in the printed table"
    return out
