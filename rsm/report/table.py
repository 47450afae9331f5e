"""The report's table cells: a number, a text, the relative difference to the paper (numbers
written by rsm.format).

A comparison with the paper always carries three cells: the paper's value, ours, and the
relative difference ``(ours - paper) / |paper|`` in percent.
"""
from __future__ import annotations

from ..format import number, rel_diff
from .blocks import Cell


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
    return Cell(number(value, sig), ("num " + cls).strip() if value is not None else ("num missing " + cls).strip(),
                title)


def text_cell(value, cls: str = "", title: str = "") -> Cell:
    return Cell("—" if value is None else str(value), cls, title)
