"""The report's sections: one module per section, found here, in the order of their ``ORDER``.

A section module defines::

    ORDER = 45            # its place in the report (sections are sorted by it, then by name)

    def build(study: ReportStudy) -> Section:
        ...

and nothing else is needed: :func:`registry` imports every module of this package (and of any
folder appended to its ``__path__``) whose name does not start with ``_``, and refuses, in one
line naming its file, one that lacks either. ``study`` is a
:class:`rsm.report.context.ReportStudy`; the section returns a :class:`rsm.report.blocks.Section`
whose blocks the HTML and Markdown templates render. See rsm/report/README.md.
"""
from __future__ import annotations

import sys
from types import ModuleType

from ...registry import discover, is_number, need

_NEEDS = (need("ORDER", is_number, "ORDER (a number: its place in the report)"),
          need("build", callable, "build(study) -> Section"))


def registry() -> tuple[ModuleType, ...]:
    """Every section module, in report order; one without ORDER or build is refused in one line
    naming its file (rsm.errors.ExtensionError)."""
    return tuple(sorted(discover(sys.modules[__name__], "report section", _NEEDS),
                        key=lambda m: (m.ORDER, m.__name__)))
