"""The report's sections: one module per section, found here, in the order of their ``ORDER``.

A section module defines::

    ORDER = 45            # its place in the report (sections are sorted by it, then by name)

    def build(study: ReportStudy) -> Section:
        ...

and nothing else is needed: :func:`registry` imports every module of this package (and of any
folder appended to its ``__path__``) whose name does not start with ``_``. ``study`` is a
:class:`rsm.report.context.ReportStudy`; the section returns a :class:`rsm.report.blocks.Section`
whose blocks the HTML and Markdown templates render. See rsm/report/README.md.
"""
from __future__ import annotations

import importlib
import pkgutil
from types import ModuleType


def registry() -> tuple[ModuleType, ...]:
    """Every section module, in report order."""
    mods = []
    for info in pkgutil.iter_modules(__path__):
        if info.name.startswith("_"):
            continue
        mod = importlib.import_module(f"{__name__}.{info.name}")
        if not callable(getattr(mod, "build", None)) or not isinstance(getattr(mod, "ORDER", None), (int, float)):
            raise TypeError(f"report section {mod.__name__} must define ORDER (a number) and build(study) -> Section")
        mods.append(mod)
    return tuple(sorted(mods, key=lambda m: (m.ORDER, m.__name__)))
