"""The study report: read a study's files, compare them with the paper, render HTML + Markdown.

``write_report(study_dir, html_path)`` is what ``rsm report`` calls; ``load_study``,
``build_report``, ``render_html`` and ``render_markdown`` are the steps. The report is the
sections of :mod:`rsm.report.sections` (one module each, ``build(study) -> Section``, where
``study`` is a :class:`~rsm.report.context.ReportStudy`); see rsm/report/README.md.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from .blocks import Section
from .build import Report, build_report
from .context import ReportStudy
from .load import Study, load_study
from .render import render_html, render_markdown


@dataclass(frozen=True)
class WrittenReport:
    html_path: Path
    markdown_path: Path
    report: Report

    @property
    def n_figures(self) -> int:
        return sum(len(s.figures) for s in self.report.sections)

    @property
    def n_tables(self) -> int:
        return sum(len(s.tables) for s in self.report.sections)


MARK_HTML = '<meta name="generator" content="rsm report">'
MARK_MD = "<!-- written by rsm report -->"


# What reports written before the marker existed (13 Dec 2026) carry instead.
LEGACY_MARKS = ('data-section="provenance"', "# Apple fruit-stalk abscission: response-surface study report")


def _is_ours(path: Path, mark: str) -> bool:
    try:
        text = path.read_text(errors="replace")
    except OSError:
        return False
    return mark in text[:4096] or any(m in text for m in LEGACY_MARKS)


def write_report(study_dir: str | Path, html_path: str | Path, figures: bool = True, force: bool = False,
                 progress=None, paper: str = "auto") -> WrittenReport:
    """Build the report of the study in ``study_dir`` and write ``html_path`` and its Markdown
    twin (same name, ``.md``) atomically; ``figures=False`` writes the tables only; ``paper``
    ("auto", "bao2024", "none") whether the study is set beside the paper (:mod:`rsm.report.scope`).

    An existing file is replaced only when an earlier ``rsm report`` wrote it, or with ``force``."""
    from ..io import ensure_writable, write_text_atomic
    from ..errors import RsmInputError

    html_path = Path(html_path)
    md_path = html_path.with_suffix(".md")
    for path, mark in ((html_path, MARK_HTML), (md_path, MARK_MD)):
        ensure_writable(path)
        if path.exists() and not force and not _is_ours(path, mark):
            raise RsmInputError(f"{path} exists and was not written by rsm report; use --force to replace it")
    report = build_report(load_study(study_dir), figures=figures, progress=progress, paper=paper)
    html = render_html(report)
    md = render_markdown(report)
    for path, text in ((html_path, html), (md_path, md)):
        write_text_atomic(path, text)
        os.chmod(path, 0o644)  # the temp file behind the atomic write is private; a report is for reading
    return WrittenReport(html_path, md_path, report)


__all__ = ["Report", "ReportStudy", "Section", "Study", "WrittenReport", "build_report", "load_study", "render_html",
           "render_markdown", "write_report"]
