"""What a report section's ``build(study)`` receives: the :class:`ReportStudy`.

It holds the study's files as :func:`rsm.report.load.load_study` found them (``study.files``,
every piece optional), the options of this report (``figures``, ``generated``), the profile of
the paper (``study.profile``, :mod:`rsm.report.bao2024`) and the helpers every section uses:
``study.safe`` runs one part so that a malformed file loses that part only (the reason goes to
``study.warnings``, which the report prints under its first section), and ``study.missing`` says
what a section cannot show and which command makes it. Results computed once and used by
several sections (the design comparison) are cached here.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

from . import bao2024
from .blocks import Paragraph
from .load import JsonPiece, Missing, Study


@dataclass(eq=False)
class ReportStudy:
    files: Study                   # the study's pieces as loaded (each may be None)
    figures: bool = True           # False: tables only, no drawn figures
    generated: str = ""            # "YYYY-MM-DD HH:MM UTC", when this report is built
    warnings: list[str] = field(default_factory=list)
    broken: list[Missing] = field(default_factory=list)   # files the sections found unusable (note_missing)
    paper: bool = True             # set the study beside the paper's tables (rsm.report.scope decides)
    profile = bao2024              # the paper's names, labels, figure map and layout

    def fit_sources(self) -> list:
        """The fits the sections show (:class:`~rsm.report.compare.FitSource`): the refit of Table 6
        and ours when the report compares with the paper, else ours only."""
        from .compare import fit_sources
        sources = fit_sources(self.files)
        return sources if self.paper else [s for s in sources if s.piece is self.files.fit]

    def title(self, own: str, paper_refs: str) -> str:
        """A section's title: ``own``, and the paper's tables or figures it sets beside ours
        (``paper_refs``, e.g. "Table 6") when the report compares with the paper."""
        return f"{own} ({paper_refs})" if self.paper else own

    @property
    def root(self) -> Path:
        return self.files.root

    def rel(self, path) -> str:
        """``path`` relative to the study folder (as written in the report)."""
        return self.files.rel(path)

    def safe(self, fn, *args, what: str, default=None):
        """``fn(*args)``; when it raises, ``default``, and the reason is noted in ``warnings``."""
        try:
            return fn(*args)
        except Exception as exc:  # noqa: BLE001 - the report must not fail on one bad piece
            self.warnings.append(f"{what}: could not be built ({type(exc).__name__}: {exc})")
            return default

    def missing(self, piece: str, what: str) -> list[Paragraph]:
        """One 'Missing: ...' paragraph per absent or unreadable file of ``piece``, with its command."""
        out = []
        for m in self.files.missing_for(piece):
            hint = f" Make it with `{m.hint}`." if m.hint else ""
            out.append(Paragraph(f"Missing: {what} ({m.path}: {m.reason}).{hint}", "missing"))
        return out

    def note_missing(self, entry: Missing) -> None:
        """Add a file a section found there but unusable to the report's missing list (once: several
        parts read the same file), so it is not only a paragraph in the section."""
        if entry not in self.broken:
            self.broken.append(entry)

    def resolve(self, path_text, piece: JsonPiece | None = None) -> Path | None:
        """A path a command recorded, as an existing file: as written, under the study, beside
        ``piece``'s file, or under the working directory; None otherwise."""
        bases = [self.root] + ([piece.path.parent] if piece is not None else []) + [Path.cwd()]
        return resolve(path_text, *bases)

    @cached_property
    def design_comparison(self):
        """(Table 6 beside our runs, its summary dict), or None when it cannot be built."""
        from .compare import design_table
        return self.safe(design_table, self.files, what="design table")

    @property
    def design_summary(self) -> dict:
        got = self.design_comparison
        return got[1] if got is not None else {}


def resolve(path_text, *bases: Path) -> Path | None:
    if not isinstance(path_text, str) or not path_text:
        return None
    p = Path(path_text)
    for cand in [p] + [b / p for b in bases]:
        if cand.is_file():
            return cand
    return None
