"""How numbers are written, everywhere: in the report, the Markdown files of ``rsm fit``,
``rsm optimise``, ``rsm diagnose`` and ``rsm validate``, and the benchmarks' tables.

- :func:`finite` — a value as a float when it is a finite number, else None (the one "float or None"),
  and :func:`float_or_nan` its inverse for reading JSON back; :func:`is_finite_number` the same test
  for a value read from TOML or JSON, and :func:`brief` such a value quoted in an error;
- :func:`number` — the report's significant-digit form ('—' when missing, scientific below 1e-3);
- :func:`general` — ``format(x, ".4g")`` with a chosen text for a missing value;
- :func:`p_value` — p-values as ANOVA tables print them ('< 0.0001');
- :func:`rel_diff` and :func:`percent` — (ours − paper) / |paper| and its signed percentage;
- :func:`json_clean` — numpy scalars to Python numbers, non-finite numbers to None (JSON-safe);
- :func:`markdown_table` — a GitHub Markdown table through pandas/tabulate, cells written as given;
- :data:`STAT_LABELS` — the names of the fit statistics, in Design-Expert's wording.
"""
from __future__ import annotations

import math

MISSING = "—"

# Design-Expert's (and Tables 7-8's) wording of the fit statistics, in its order
STAT_LABELS = {"std_dev": "Std. Dev.", "mean": "Mean", "cv_percent": "C.V. %", "r2": "R²", "adj_r2": "Adjusted R²",
               "pred_r2": "Predicted R²", "press": "PRESS", "adeq_precision": "Adeq Precision"}


def finite(value) -> float | None:
    """``value`` as a float when it is a finite number (numpy scalars and numeric text such as
    '0.012' included), else None: booleans, None, NaN, infinities and other text ('<0.0001')."""
    if value is None or isinstance(value, bool):
        return None
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):  # OverflowError: an integer beyond any float
        return None
    return v if math.isfinite(v) else None


def is_finite_number(value) -> bool:
    """True for an int or float (not a bool) that a float holds finitely. TOML and JSON read a number
    written in digits as an exact int, so ``1000...0`` (400 zeros) is an int no float can hold: not
    finite here, where ``math.isfinite`` would raise OverflowError."""
    return not isinstance(value, bool) and isinstance(value, (int, float)) and finite(value) is not None


def brief(value, limit: int = 60) -> str:
    """``repr(value)`` for an error message, cut to ``limit`` characters with its length beyond that
    (a 400-digit integer from a file stays a readable line)."""
    text = repr(value)
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text):,} characters)"


def float_or_nan(value) -> float:
    """A number read back from JSON as a float; null (how a non-finite number is written) is NaN."""
    v = finite(value)
    return float("nan") if v is None else v


def number(value, sig: int = 4) -> str:
    """A number with ``sig`` significant digits (scientific below 1e-3 and from 1e6 on), a Python
    int as written, booleans as yes/no, text as given; '—' for None and non-finite numbers."""
    if value is None:
        return MISSING
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        return "yes" if value else "no"
    try:
        v = float(value)
    except (TypeError, ValueError):
        return str(value)
    if not math.isfinite(v):
        return MISSING
    if v == int(v) and abs(v) < 1e6 and isinstance(value, int):
        return str(int(v))
    if v != 0 and (abs(v) < 1e-3 or abs(v) >= 1e6):
        return f"{v:.{sig - 1}e}"
    return f"{v:.{sig}g}"


def general(value, digits: int = 4, missing: str = "-") -> str:
    """``value`` in the ``g`` format with ``digits`` significant digits; ``missing`` for None and
    NaN; a non-number (text, an int that is a count) as ``str``."""
    if value is None:
        return missing
    if isinstance(value, (str, bool, int)) and not hasattr(value, "dtype"):
        return str(value)
    try:
        v = float(value)
    except (TypeError, ValueError):
        return str(value)
    if v != v:
        return missing
    return f"{v:.{digits}g}"


def p_value(value, missing: str = MISSING) -> str:
    """A p-value as ANOVA tables print it: '< 0.0001' below 1e-4, else four decimals; text as given."""
    if isinstance(value, str):
        return value
    v = finite(value)
    if v is None:
        return missing
    return "< 0.0001" if v < 1e-4 else f"{v:.4f}"


def rel_diff(ours, paper) -> float | None:
    """(ours - paper) / |paper|, or None when either is missing or the paper's value is 0."""
    o, p = finite(ours), finite(paper)
    if o is None or p is None or p == 0:
        return None
    return (o - p) / abs(p)


def percent(fraction, missing: str = MISSING) -> str:
    """A signed relative difference in percent, one decimal: 0.0123 -> '+1.2%'."""
    v = finite(fraction)
    return missing if v is None else f"{100 * v:+.1f}%"


def json_clean(obj):
    """JSON-safe copy: numpy scalars and arrays to Python numbers and lists, tuples to lists,
    non-finite floats to None."""
    if isinstance(obj, dict):
        return {k: json_clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_clean(v) for v in obj]
    if hasattr(obj, "tolist") and hasattr(obj, "dtype"):  # numpy scalar or array
        return json_clean(obj.tolist())
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    return obj


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def markdown_table(rows, columns) -> str:
    """A GitHub-flavoured Markdown table of ``rows`` (sequences of cells) under ``columns``,
    through pandas' ``DataFrame.to_markdown`` (tabulate). Cells are written as given (already
    formatted text stays as it is: no number parsing); '|' in a cell is escaped."""
    import pandas as pd

    frame = pd.DataFrame([[_cell(c) for c in row] for row in rows], columns=[_cell(c) for c in columns], dtype=object)
    if frame.empty:
        return "| " + " | ".join(frame.columns) + " |\n|" + "---|" * len(frame.columns)
    return frame.to_markdown(index=False, disable_numparse=True)


def frame_markdown(frame, floatfmt: str = ".6g") -> str:
    """A DataFrame as a Markdown table, numbers in ``floatfmt`` (``rsm fit``'s tables), missing
    values as blank cells (not 'nan')."""
    import pandas as pd

    frame = frame.astype(object).where(pd.notna(frame), None)
    return frame.to_markdown(index=False, floatfmt=floatfmt, missingval="")
