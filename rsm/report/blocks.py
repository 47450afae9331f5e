"""The pieces a report section is made of, rendered both to HTML and to Markdown.

A :class:`Section` is a key (its HTML anchor and ``data-section``), a title and a tuple of
blocks; a block is a :class:`Paragraph`, an :class:`Equation`, a :class:`Table` (rows of
:class:`Cell`) or a :class:`Figure` (PNG bytes). Each block has a ``kind`` that the templates
switch on, so a new section needs no template change.

A comparison with the paper always carries three cells: the paper's value, ours, and the
relative difference ``(ours - paper) / |paper|`` in percent.
"""
from __future__ import annotations

import base64
from dataclasses import dataclass, field
from pathlib import Path


@dataclass(frozen=True)
class Cell:
    text: str
    cls: str = ""          # CSS class: "misprint", "miss", "ok", "num", "missing"
    title: str = ""        # hover text (HTML) / footnote (Markdown)


@dataclass(frozen=True)
class Table:
    title: str
    columns: tuple[str, ...]
    rows: tuple[tuple[Cell, ...], ...]
    groups: tuple[tuple[str, int], ...] = ()   # optional header row above the columns: (label, span)
    notes: tuple[str, ...] = ()
    key: str = ""                                # anchor / test handle

    @property
    def n_rows(self) -> int:
        return len(self.rows)

    @property
    def kind(self) -> str:
        return "table"


@dataclass(frozen=True)
class Figure:
    """One PNG image of the report, as bytes, with its caption."""

    key: str
    caption: str
    png: bytes = field(repr=False)
    alt: str = ""

    @property
    def kind(self) -> str:
        return "figure"


@dataclass(frozen=True)
class Paragraph:
    text: str
    cls: str = ""        # "missing" for what the study lacks
    kind: str = "paragraph"


@dataclass(frozen=True)
class Equation:
    source: str
    units: str
    text: str
    kind: str = "equation"


@dataclass(frozen=True)
class Section:
    """One numbered section of the report: ``key`` is its anchor, ``blocks`` what it shows."""

    key: str
    title: str
    blocks: tuple = ()

    @property
    def tables(self) -> list[Table]:
        return [b for b in self.blocks if isinstance(b, Table)]

    @property
    def figures(self) -> list[Figure]:
        return [b for b in self.blocks if isinstance(b, Figure)]


def data_uri(png: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def png_figure(path: Path, key: str, caption: str) -> Figure | None:
    """A PNG file as a figure, or None when it cannot be read or is not a PNG."""
    try:
        data = path.read_bytes()
    except OSError:
        return None
    if not data.startswith(b"\x89PNG"):
        return None
    return Figure(key, caption, data, alt=path.name)
