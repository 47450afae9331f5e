"""Parameter files and named setups: what a run's solver parameters are built from.

- A **parameter file** has the format of ``solver/params.toml``: ``KEY = VALUE`` lines, in
  ``[sections]`` that are for reading only (every key is a flat solver parameter). It overrides
  the solver's defaults; an unknown name, a key given twice, or a value of the wrong type is a
  one-line error.
- A **setups file** names rigs: ``[NAME]`` tables with an optional ``description`` and a
  ``params`` table of the parameters that rig fixes, e.g.::

      [chuck]
      description = "three-jaw chuck on servo motors: holds the fruit's attitude"
      params = { fruit_tilt_free = 0.0 }

  A setup overrides only what it names.

Precedence, lowest first: the solver's defaults, ``--params FILE``, ``--setup NAME``,
``--param KEY=VALUE``. The result is one overrides dict; the run key hashes the full parameter
set it produces (``rsm.runs.keys``), so different parameters never share a stored result.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from ..errors import RsmInputError
from ..format import brief, is_finite_number
from ..io import read_text

DEFAULT_SETUPS = "bao2024"          # the shipped setups: rsm/data/bao2024/bao2024_setups.toml
_SETUP_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_-]*$")


@dataclass(frozen=True)
class Setup:
    """One rig: its name, what it is, and the solver parameters it fixes (name -> value)."""

    name: str
    description: str
    overrides: tuple[tuple[str, object], ...]

    def as_dict(self) -> dict:
        return dict(self.overrides)


def _read_toml(path: Path, what: str) -> dict:
    text = read_text(path, what)  # a folder, a missing file, not UTF-8: one line, as for every input
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise RsmInputError(f"{what} {path} is not valid TOML: {str(exc).splitlines()[0]}") from None


def check_value(name: str, value, defaults: dict, where: str):
    """``value`` for parameter ``name``, typed like its default; one-line RsmInputError otherwise."""
    if name not in defaults:
        raise RsmInputError(f"{where}: the solver has no parameter {name!r}")
    default = defaults[name]
    if isinstance(default, str):
        if not isinstance(value, str):
            raise RsmInputError(f"{where}: {name} = {value!r} must be a string")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RsmInputError(f"{where}: {name} = {brief(value)} is not a number")
    if not is_finite_number(value):
        raise RsmInputError(f"{where}: {name} = {brief(value)} is not a finite number")
    return float(value) if isinstance(default, float) else value


def read_params_file(path: str | Path, defaults: dict) -> dict:
    """The overrides (name -> value) of a parameter file, checked against the solver's ``defaults``."""
    path = Path(path)
    data = _read_toml(path, "parameter file")
    where = f"parameter file {path}"
    flat: dict = {}

    def put(key, value):
        if key in flat:
            raise RsmInputError(f"{where}: {key} is given twice")
        flat[key] = check_value(key, value, defaults, where)

    for key, value in data.items():
        if isinstance(value, dict):
            for sub, inner in value.items():
                if isinstance(inner, dict):
                    raise RsmInputError(f"{where}: [{key}.{sub}] is nested; sections hold KEY = VALUE only")
                put(sub, inner)
        else:
            put(key, value)
    return flat


def read_setups(path: str | Path, defaults: dict) -> dict[str, Setup]:
    """The setups of a setups file (name -> Setup), each checked against the solver's ``defaults``."""
    path = Path(path)
    data = _read_toml(path, "setups file")
    where = f"setups file {path}"
    setups = {}
    for name, table in data.items():
        if not _SETUP_NAME.match(name):
            raise RsmInputError(f"{where}: setup name {name!r} must be letters, digits, _ or -")
        if not isinstance(table, dict):
            raise RsmInputError(f"{where}: {name} must be a table [{name}] with a params table")
        extra = set(table) - {"description", "params"}
        if extra:
            raise RsmInputError(f"{where}: setup {name} has unknown key {sorted(extra)[0]!r} "
                                "(expected description and params)")
        params = table.get("params", {})
        if not isinstance(params, dict):
            raise RsmInputError(f"{where}: setup {name}: params must be a table")
        description = table.get("description", "")
        if not isinstance(description, str):
            raise RsmInputError(f"{where}: setup {name}: description must be a string")
        overrides = tuple((k, check_value(k, v, defaults, f"{where} setup {name}")) for k, v in params.items())
        setups[name] = Setup(name, description, overrides)
    if not setups:
        raise RsmInputError(f"{where} defines no setup")
    return setups


def default_setups_path() -> Path:
    from ..reference import reference_path

    return reference_path("setups.toml", DEFAULT_SETUPS)


def compose_overrides(file_overrides: dict | None = None, setup: Setup | None = None,
                      overrides: dict | None = None) -> dict:
    """One overrides dict: the parameter file's, then the setup's, then explicit ones on top."""
    out = dict(file_overrides or {})
    if setup is not None:
        out.update(setup.as_dict())
    out.update(overrides or {})
    return out


def resolve_setup(name: str | None, setups_path: str | Path | None, defaults: dict,
                  option: str = "--setup") -> Setup | None:
    """The setup called ``name`` in ``setups_path`` (default: the shipped file), or None; ``option``
    is how the user named it, for the error."""
    if name is None:
        if setups_path is not None:
            raise RsmInputError("--setups FILE needs --setup NAME")
        return None
    path = Path(setups_path) if setups_path is not None else default_setups_path()
    setups = read_setups(path, defaults)
    if name not in setups:
        raise RsmInputError(f"{option} {name}: no such setup in {path} (it has {', '.join(sorted(setups))})")
    return setups[name]


CALIBRATED_BY = "# Written by rsm calibrate"   # the first line of a file rsm calibrate --params-out wrote


def calibrated_fidelity(path: str | Path) -> str | None:
    """The fidelity a parameter file was calibrated at, when ``rsm calibrate --params-out`` wrote
    it (its header's ``fidelity NAME``); None for any other file."""
    try:
        with open(path, encoding="utf-8") as fh:
            header = [fh.readline() for _ in range(2)]
    except (OSError, UnicodeDecodeError):
        return None
    if not header[0].startswith(CALIBRATED_BY):
        return None
    match = re.search(r"\bfidelity (\w+)\s*$", header[1])
    return match.group(1) if match else None


def params_toml(overrides: dict, comment: str = "") -> str:
    """A parameter file (the format ``read_params_file`` reads) holding ``overrides``."""
    import json

    lines = [f"# {line}" if line else "#" for line in comment.splitlines()]
    lines.append("[calibrated]")
    for name in sorted(overrides):
        value = overrides[name]
        text = json.dumps(value) if isinstance(value, str) else repr(float(value))
        lines.append(f"{name} = {text}")
    return "\n".join(lines) + "\n"
