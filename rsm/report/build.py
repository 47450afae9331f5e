"""Assemble the report: every section of :mod:`rsm.report.sections`, in order, built from one
:class:`ReportStudy`.

Nothing here raises because a piece of the study is absent or malformed: each section says
what it could not show and which command makes the missing file; what could not be built at
all is listed under the first section.
"""
from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass, field

from ..errors import ExtensionError
from ..registry import file_of
from . import bao2024
from .blocks import Paragraph, Section
from .context import ReportStudy
from .load import Missing, Study
from .scope import compares_paper, own_missing
from .sections import registry

# The title of a study reported on its own (not beside the paper: rsm.report.scope).
OWN_TITLE = "Response-surface study report"


@dataclass(frozen=True)
class Report:
    title: str
    generated_utc: str
    sections: tuple[Section, ...]
    missing: tuple[Missing, ...]
    study_root: str
    warnings: tuple[str, ...] = field(default=())
    paper: bool = True          # the study is set beside the paper's tables


    def section(self, key: str) -> Section | None:
        return next((s for s in self.sections if s.key == key), None)


def build_report(study: Study, now: _dt.datetime | None = None, figures: bool = True, progress=None,
                 paper: str = "auto") -> Report:
    """The whole report of ``study``; ``figures=False`` leaves out the drawn figures (tables only).
    ``progress(title)`` (optional) is called as each section is done. ``paper``: "bao2024" sets the
    study beside the paper's tables, "none" reports it on its own, "auto" chooses by the study's
    factors (:func:`rsm.report.scope.compares_paper`)."""
    now = now or _dt.datetime.now(_dt.timezone.utc)
    ctx = ReportStudy(study, figures=figures, generated=now.strftime("%Y-%m-%d %H:%M UTC"),
                      paper=compares_paper(study, paper))
    tick = progress or (lambda title: None)
    sections = []
    built_by = {}  # section key -> the module that built it: a key is an HTML anchor, so it is unique
    for module in registry():
        section = ctx.safe(module.build, ctx, what=f"section {module.__name__.rsplit('.', 1)[-1]}")
        if section is not None and not isinstance(section, Section):
            ctx.warnings.append(f"section {module.__name__.rsplit('.', 1)[-1]}: could not be built ({file_of(module)}: "
                                f"build returned {type(section).__name__}, not a Section)")
            continue
        if section is not None:
            if section.key in built_by:
                raise ExtensionError(f"report sections {built_by[section.key]} and {module.__name__} both have the key "
                                     f"{section.key!r}; a section's key is its HTML anchor and must be unique")
            built_by[section.key] = module.__name__
            sections.append(section)
            tick(section.title)
    if ctx.warnings and sections:
        first = sections[0]
        sections[0] = Section(first.key, first.title, first.blocks + tuple(Paragraph(w, "missing") for w in ctx.warnings))
    missing = study.missing if ctx.paper else own_missing(study)
    return Report(bao2024.TITLE if ctx.paper else OWN_TITLE, ctx.generated, tuple(sections),
                  missing + tuple(ctx.broken), str(study.root.resolve()), tuple(ctx.warnings), ctx.paper)
