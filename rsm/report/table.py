"""The report's table form (rendered both to HTML and Markdown) and number formatting.

A comparison with the paper always carries three cells: the paper's value, ours, and the
relative difference ``(ours - paper) / |paper|`` in percent.
"""
from __future__ import annotations

import math

from .blocks import Cell, Figure, Table  # noqa: F401  (the cells' types)


def fmt(value, sig: int = 4) -> str:
    """A number with ``sig`` significant digits; '—' for None/NaN; strings pass through."""
    if value is None:
        return "—"
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        return "yes" if value else "no"
    try:
        v = float(value)
    except (TypeError, ValueError):
        return str(value)
    if not math.isfinite(v):
        return "—"
    if v == int(v) and abs(v) < 1e6 and isinstance(value, int):
        return str(int(v))
    if v != 0 and (abs(v) < 1e-3 or abs(v) >= 1e6):
        return f"{v:.{sig - 1}e}"
    return f"{v:.{sig}g}"


def fmt_p(value) -> str:
    """p-values the way ANOVA tables print them: '< 0.0001' below 1e-4."""
    if isinstance(value, str):
        return value
    if value is None:
        return "—"
    v = float(value)
    if not math.isfinite(v):
        return "—"
    return "< 0.0001" if v < 1e-4 else f"{v:.4f}"


def rel_diff(ours, paper) -> float | None:
    """(ours - paper) / |paper|, or None when either is missing or the paper's value is 0."""
    if ours is None or paper is None:
        return None
    try:
        o, p = float(ours), float(paper)
    except (TypeError, ValueError):
        return None
    if not (math.isfinite(o) and math.isfinite(p)) or p == 0:
        return None
    return (o - p) / abs(p)


def diff_cell(ours, paper, tolerance: float | None = None) -> Cell:
    """The relative difference as a signed percentage; marked 'miss' beyond ``tolerance``."""
    d = rel_diff(ours, paper)
    if d is None:
        if ours is not None and paper is not None:
            try:
                if float(paper) == 0:
                    return Cell(f"abs {float(ours) - float(paper):+.3g}", "num")
            except (TypeError, ValueError):
                pass
        return Cell("—", "num missing" if ours is None else "num")
    cls = "num"
    if tolerance is not None:
        cls += " miss" if abs(d) > tolerance else " ok"
    return Cell(f"{100 * d:+.1f}%", cls)


def num_cell(value, sig: int = 4, cls: str = "", title: str = "") -> Cell:
    return Cell(fmt(value, sig), ("num " + cls).strip() if value is not None else ("num missing " + cls).strip(),
                title)


def text_cell(value, cls: str = "", title: str = "") -> Cell:
    return Cell("—" if value is None else str(value), cls, title)
