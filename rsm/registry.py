"""Discovery of rsm's extension points: design types, presets, commands, report sections, population
distributions and the diagnosis's candidate kinds are each a package whose modules are found here.

``discover(package, what, needs, key=None)`` imports every module of ``package`` (and of any folder
appended to its ``__path__``) whose name does not start with ``_``, in name order, and checks that
each defines what its registry needs. A module that cannot be imported, lacks a required name or
repeats another module's ``key`` is refused with one line naming its file
(:class:`rsm.errors.ExtensionError`), never skipped: a new file that is not picked up would
otherwise look like a working extension. (solver/ imports nothing of rsm; its two registries,
solver/effects and solver/candidates, check their modules themselves.)
"""
from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path
from types import ModuleType
from typing import Callable, NamedTuple

from .errors import ExtensionError

_ROOT = Path(__file__).resolve().parents[1]


class Need(NamedTuple):
    """One thing a module must define: any one of ``names`` (alternatives) passing ``check``;
    ``what`` says it in the error (e.g. "NAME (text)")."""

    names: tuple[str, ...]
    check: Callable[[object], bool]
    what: str


def is_text(value) -> bool:
    return isinstance(value, str) and bool(value.strip())


def is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def need(names: str, check: Callable[[object], bool], what: str) -> Need:
    """``names``: one attribute, or alternatives separated by ``|`` (``"coded|generate"``)."""
    return Need(tuple(names.split("|")), check, what)


def shown(path) -> str:
    """A module's file as a message shows it: relative to the checkout when inside it."""
    path = Path(path).resolve()
    try:
        return str(path.relative_to(_ROOT))
    except ValueError:
        return str(path)


def file_of(module: ModuleType) -> str:
    """The file of an imported module as messages show it (its name when it has no file)."""
    path = getattr(module, "__file__", None)
    return shown(path) if path else module.__name__


def _file_of(info: pkgutil.ModuleInfo) -> str:
    folder = Path(getattr(info.module_finder, "path", "."))
    return shown(folder / info.name / "__init__.py" if info.ispkg else folder / f"{info.name}.py")


def discover(package: ModuleType, what: str, needs: tuple[Need, ...], key: str | None = None) -> tuple[ModuleType, ...]:
    """Every extension module of ``package`` in name order, each checked against ``needs``;
    ``what`` names the extension point in errors ("design type"). With ``key`` (an attribute in
    ``needs``), two modules with the same value of it are refused, naming both files."""
    found, by_key = [], {}
    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        where = _file_of(info)
        try:
            module = importlib.import_module(f"{package.__name__}.{info.name}")
        except ExtensionError:
            raise
        except Exception as exc:  # noqa: BLE001 - any failure of an extension's import is told in one line
            line = f" (line {exc.lineno})" if isinstance(exc, SyntaxError) and exc.lineno else ""
            raise ExtensionError(f"{what} {where} cannot be imported{line}: {type(exc).__name__}: {exc}") from exc
        for n in needs:
            if not any(n.check(getattr(module, name, None)) for name in n.names):
                raise ExtensionError(f"{what} {where} defines no {n.what}")
        if key is not None:
            value = getattr(module, key)
            if value in by_key:
                raise ExtensionError(f"{what} {where} has the {key} {value!r} of {by_key[value]}; each must be unique")
            by_key[value] = where
        found.append(module)
    return tuple(found)
