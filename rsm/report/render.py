"""Render a Report to HTML (images embedded as data URIs, so the page opens from disk alone)
and to Markdown (the same tables; figures by caption)."""
from __future__ import annotations

from importlib import resources

import jinja2

from .blocks import Table, data_uri
from .build import Report


def _group_of(table: Table, index: int) -> str:
    """The group label above column ``index`` (Markdown has one header row)."""
    pos = 0
    for text, span in table.groups:
        if pos <= index < pos + span:
            return text
        pos += span
    return ""


def _md(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _md_table(table: Table) -> str:
    """A GitHub-flavoured Markdown table; group labels are folded into the column names."""
    heads = [_md((_group_of(table, i) + " " + c).strip()) for i, c in enumerate(table.columns)]
    lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    for row in table.rows:
        # Markdown has no hover text: a failed run's reason goes into its cell.
        cells = [_md(c.text + (" †" if "misprint" in c.cls else f" ({c.title})" if c.title else "")) for c in row]
        lines.append("| " + " | ".join(cells) + " |")
    marks = []
    for row in table.rows:
        for c in row:
            if "misprint" in c.cls and c.title and (c.text, c.title) not in marks:
                marks.append((c.text, c.title))
    out = "\n".join(lines)
    if table.notes:
        out += "\n\n" + "\n\n".join(table.notes)
    if marks:
        out += "\n\n" + "\n".join(f"- † {t}: {why}" for t, why in marks)
    return out


def _env() -> jinja2.Environment:
    loader = jinja2.FileSystemLoader(str(resources.files("rsm.report") / "templates"))
    env = jinja2.Environment(loader=loader, autoescape=jinja2.select_autoescape(["html.j2"]),
                             undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True,
                             keep_trailing_newline=True)
    env.filters["data_uri"] = data_uri
    env.filters["md"] = _md
    env.filters["md_table"] = _md_table
    return env


def render_html(report: Report) -> str:
    return _env().get_template("report.html.j2").render(report=report)


def render_markdown(report: Report) -> str:
    text = _env().get_template("report.md.j2").render(report=report)
    # Collapse the blank lines the template's control blocks leave behind.
    out, blank = [], 0
    for line in text.splitlines():
        blank = blank + 1 if not line.strip() else 0
        if blank <= 1:
            out.append(line.rstrip())
    return "\n".join(out).strip() + "\n"
