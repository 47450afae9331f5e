"""Which solver a campaign calls: ``package.module:function``, resolved with importlib (never eval).

A solver declares, in the module of its function or in its top-level package:

- ``SOLVER_VERSION``; the run key hashes it with a fingerprint of the package's source files, so
  that a run key changes when the solver's code does;
- ``INPUT_NAMES``: the names of its inputs, which are a design's columns (floats);
- ``OUTPUT_NAMES``: the names of its responses, the results' columns;
- optionally ``INPUT_TYPE``: called with the inputs as keywords, it makes the solve function's
  first argument and raises for an impossible value (without it the function gets a dict).

The parameter loader is, by convention, ``load_params`` in the same module. The function is
called as ``function(inputs, params, fidelity=...)`` and returns an object (or mapping) with
``status``, ``reason``, each output by name and optionally ``outcome`` and the histories.
"""
from __future__ import annotations

import dataclasses
import importlib
import math
import re
from dataclasses import dataclass
from typing import Callable

from ..errors import RsmInputError

DEFAULT_SOLVER = "solver:simulate"
# columns of a design or a results file that are not the solver's: no input or output may take them
RESERVED_COLUMNS = ("run", "block", "sample", "status", "reason", "run_key", "outcome")
_SPEC = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*:[A-Za-z_][A-Za-z0-9_]*$")


def split_spec(spec: str) -> tuple[str, str]:
    if not _SPEC.match(spec or ""):
        raise RsmInputError(f"solver {spec!r} must be package.module:function, e.g. {DEFAULT_SOLVER}")
    module, attr = spec.split(":")
    return module, attr


def loader_spec_for(spec: str) -> str:
    module, _ = split_spec(spec)
    return f"{module}:load_params"


def load_callable(spec: str):
    """Import ``module`` and return its attribute ``function``; one-line RsmInputError otherwise."""
    module_name, attr = split_spec(spec)
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise RsmInputError(f"solver {spec!r}: cannot import {module_name}: {exc}") from None
    fn = getattr(module, attr, None)
    if not callable(fn):
        raise RsmInputError(f"solver {spec!r}: module {module_name} has no function {attr}")
    return fn


NOT_SOLVED = "candidates"  # a solver package's folder that no solve reads (see source_fingerprint)


def source_fingerprint(module_name: str) -> str:
    """sha256 (12 hex digits) of the source files (.py, .toml, .json) of a module's top-level
    package: a solver edited without bumping SOLVER_VERSION still gets new run keys."""
    import hashlib
    from pathlib import Path

    top = importlib.import_module(module_name.split(".")[0])
    files = getattr(top, "__path__", None)
    root = Path(list(files)[0]) if files else Path(top.__file__).parent
    digest = hashlib.sha256()
    # ``candidates/`` (solver/candidates: the calibration's bounds and off values of effects) does
    # not take part in a solve, so editing a bound does not throw away every stored run
    paths = [top.__file__] if not files else sorted(
        p for p in root.rglob("*") if p.suffix in (".py", ".toml", ".json") and "__pycache__" not in p.parts
        and p.relative_to(root).parts[0] != NOT_SOLVED)
    for path in paths:
        path = Path(path)
        digest.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:12]


def solver_version(spec: str) -> str:
    """``SOLVER_VERSION+SOURCE_FINGERPRINT`` of the solver module (or of its top-level package)."""
    module_name, _ = split_spec(spec)
    for name in (module_name, module_name.split(".")[0]):
        version = getattr(importlib.import_module(name), "SOLVER_VERSION", None)
        if version is not None:
            return f"{version}+src.{source_fingerprint(module_name)}"
    raise RsmInputError(f"solver {spec!r}: neither {module_name} nor its package defines SOLVER_VERSION")


@dataclass(frozen=True)
class SolverIO:
    """What a solver reads and returns, as it declares them (see the module docstring)."""

    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    make_inputs: Callable = dict   # the input names as keywords -> the solve function's first argument


def _names(spec: str, what: str, value) -> tuple[str, ...]:
    names = tuple(value) if isinstance(value, (tuple, list)) else ()
    if not names or not all(isinstance(n, str) and n.isidentifier() for n in names) or len(set(names)) < len(names):
        raise RsmInputError(f"solver {spec!r}: {what} must be a non-empty tuple of distinct identifiers, not {value!r}")
    taken = [n for n in names if n in RESERVED_COLUMNS]
    if taken:
        raise RsmInputError(f"solver {spec!r}: {what} uses the reserved column name {taken[0]!r}")
    return names


def solver_io(spec: str) -> SolverIO:
    """The ``INPUT_NAMES``, ``OUTPUT_NAMES`` and ``INPUT_TYPE`` of the solver's module (or its package)."""
    module_name, _ = split_spec(spec)
    for name in (module_name, module_name.split(".")[0]):
        module = importlib.import_module(name)
        inputs, outputs = getattr(module, "INPUT_NAMES", None), getattr(module, "OUTPUT_NAMES", None)
        if inputs is not None and outputs is not None:
            io = SolverIO(_names(spec, "INPUT_NAMES", inputs), _names(spec, "OUTPUT_NAMES", outputs),
                          getattr(module, "INPUT_TYPE", None) or dict)
            if set(io.input_names) & set(io.output_names):
                raise RsmInputError(f"solver {spec!r}: a name is both an input and an output")
            return io
    raise RsmInputError(f"solver {spec!r}: neither {module_name} nor its package declares INPUT_NAMES and "
                        f"OUTPUT_NAMES")


@dataclass(frozen=True)
class SolverRef:
    """A resolved solver: what to call in the workers, what identifies its results, and its names."""

    spec: str            # package.module:function
    loader_spec: str     # package.module:load_params
    version: str         # SOLVER_VERSION
    io: SolverIO

    @property
    def input_names(self) -> tuple[str, ...]:
        return self.io.input_names

    @property
    def output_names(self) -> tuple[str, ...]:
        return self.io.output_names


def resolve_solver(spec: str = DEFAULT_SOLVER) -> SolverRef:
    load_callable(spec)
    loader = loader_spec_for(spec)
    load_callable(loader)
    return SolverRef(spec=spec, loader_spec=loader, version=solver_version(spec), io=solver_io(spec))


def params_to_dict(params) -> dict:
    """SolverParams (a frozen dataclass) -> plain dict."""
    if dataclasses.is_dataclass(params):
        return dataclasses.asdict(params)
    if isinstance(params, dict):
        return dict(params)
    raise RsmInputError(f"solver parameters of type {type(params).__name__} are not a dataclass")


def parse_param_value(text: str):
    """``--param`` values are JSON scalars (``1e-4``, ``true``, ``"x"``); anything else is a string."""
    import json

    try:
        value = json.loads(text)
    except ValueError:
        return text
    if isinstance(value, (dict, list)):
        raise RsmInputError(f"--param value {text!r} must be a number, true/false or a string")
    if isinstance(value, float) and not math.isfinite(value):  # JSON reads 1e999 as inf and accepts NaN
        raise RsmInputError(f"--param value {text!r} is not a finite number")
    return value


def solver_defaults(ref: SolverRef) -> dict:
    """The solver's default parameters as a plain dict (what a parameter file is checked against)."""
    from solver.interface import SolverInputError

    try:
        return params_to_dict(load_callable(ref.loader_spec)(None))
    except SolverInputError as exc:
        raise RsmInputError(f"solver parameters: {exc}") from None


def build_params(ref: SolverRef, assignments: list[str] | None, base: dict | None = None) -> tuple[dict, dict]:
    """Parse ``KEY=VALUE`` assignments and load the solver's parameters with them.

    ``base``: overrides applied first (a ``--params`` file and a ``--setup``,
    ``rsm.runs.paramfiles``), which the assignments may override in turn.

    Returns ``(overrides, params)``: the overrides as given (ints promoted to float where the
    default is a float, so ``--param x=1`` and ``x=1.0`` are the same run) and the full
    parameter set as a plain dict (what the run key hashes).
    """
    from solver.interface import SolverInputError

    loader = load_callable(ref.loader_spec)
    try:
        defaults = params_to_dict(loader(None))
    except SolverInputError as exc:
        raise RsmInputError(f"solver parameters: {exc}") from None
    overrides: dict = dict(base or {})
    given: set = set()
    for text in assignments or []:
        if "=" not in text:
            raise RsmInputError(f"--param {text!r} must be KEY=VALUE, e.g. viscosity_s=1e-4")
        key, raw = (s.strip() for s in text.split("=", 1))
        if not key or not raw:
            raise RsmInputError(f"--param {text!r} must be KEY=VALUE, e.g. viscosity_s=1e-4")
        if key in given:
            raise RsmInputError(f"--param {key} is given twice")
        given.add(key)
        if key not in defaults:
            raise RsmInputError(f"--param {key}: the solver has no parameter of that name")
        value = parse_param_value(raw)
        default = defaults[key]
        if isinstance(default, str):
            value = raw  # a text parameter takes the text as written, even "2" or "true"
        elif isinstance(default, bool) and not isinstance(value, bool):
            raise RsmInputError(f"--param {key}: {raw!r} must be true or false")
        if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if isinstance(default, (int, float)) and not isinstance(default, bool) and not isinstance(value, (int, float)):
            raise RsmInputError(f"--param {key}: {raw!r} is not a number")
        overrides[key] = value
    try:
        params = params_to_dict(loader(overrides or None))
    except SolverInputError as exc:
        raise RsmInputError(f"--param: {exc}") from None
    except (TypeError, ValueError) as exc:
        raise RsmInputError(f"--param: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") from None
    return overrides, params


def design_row_params(design, overrides: dict, loader, explicit=()) -> list[tuple[dict, dict]] | None:
    """Per row of ``design`` (rsm.runs.design.DesignFile) that has parameter columns, the
    campaign's ``(overrides, params)``: the row's values over ``overrides``, loaded by the solver's
    ``loader``; None when the design has no parameter column (every row then uses the campaign's).

    A row's value replaces an override of the same name from a parameter file or a setup (they
    state one apple; the design varies it), but a name in ``explicit`` (the user's ``--param``) that
    is also a column is refused, as is any row whose parameters the loader refuses (one line naming
    the row), so a bad value stops the campaign before any run starts."""
    from solver.interface import SolverInputError

    columns = design.parameter_columns
    if not columns:
        return None
    clash = [c for c in columns if c in set(explicit)]
    if clash:
        raise RsmInputError(f"--param {clash[0]} is also a column of the design {design.path}")
    out = []
    for i, row in enumerate(design.parameters):
        mine = {**overrides, **row}
        try:
            params = params_to_dict(loader(mine))
        except (SolverInputError, TypeError, ValueError) as exc:
            raise RsmInputError(f"design {design.path} {design.label(i)}: "
                                f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") from None
        out.append((mine, params))
    return out
