"""Factors: a name with a low and a high value, and coding to [-1, +1] over that range.

Units travel in the name (``angle_deg``, ``pull_mm_s``). The ranges of a design travel with
its CSV in a sidecar file ``NAME.factors.json`` so that every later command codes the same way.
"""
from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import RsmInputError
from .format import brief, is_finite_number

# Beyond 1e15 float64 cannot tell neighbouring whole numbers apart (2**53 ~ 9e15), and the cubes in
# a model's actual-unit coefficients would overflow long before any real factor needed such values.
MAX_FACTOR_MAGNITUDE = 1e15
# A range narrower than this fraction of its values leaves too few floating-point steps to code.
MIN_RELATIVE_RANGE = 1e-12  # about 4,500 floating-point steps across the range
# A range narrower than this (in any unit) makes 1/range**3, in a cubic model's actual-unit
# coefficients, approach overflow.
MIN_RANGE = 1e-30


@dataclass(frozen=True)
class Factor:
    """One factor with its range in actual units."""

    name: str
    low: float
    high: float

    def __post_init__(self):
        if not isinstance(self.name, str):
            raise RsmInputError(f"factor name {self.name!r} must be text such as angle_deg")
        for value in (self.low, self.high):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise RsmInputError(f"factor {self.name}: low and high must be numbers, not {value!r}")
        if not self.name or not self.name.replace("_", "a").isalnum() or self.name[0].isdigit():
            raise RsmInputError(f"factor name {self.name!r} must be an identifier such as angle_deg")
        if not (is_finite_number(self.low) and is_finite_number(self.high)):
            raise RsmInputError(f"factor {self.name}: low and high must be finite numbers, not "
                                f"{brief(self.low)} and {brief(self.high)}")
        if not self.low < self.high:
            raise RsmInputError(f"factor {self.name}: low ({self.low:g}) must be below high ({self.high:g})")
        check_magnitude(f"factor {self.name}: {self.low:g}:{self.high:g}", self.low, self.high)
        if not self.high - self.low >= MIN_RANGE:
            raise RsmInputError(f"factor {self.name}: the range {self.low!r}:{self.high!r} is narrower than "
                                f"{MIN_RANGE:g}; rescale it (choose other units)")
        if not self.high - self.low > MIN_RELATIVE_RANGE * max(abs(self.low), abs(self.high)):
            raise RsmInputError(f"factor {self.name}: the range {self.low!r}:{self.high!r} is too narrow to code "
                                f"in floating point (at least {MIN_RELATIVE_RANGE:g} of its magnitude)")

    @property
    def centre(self) -> float:
        return 0.5 * (self.low + self.high)

    @property
    def half_range(self) -> float:
        return 0.5 * (self.high - self.low)

    def code(self, actual):
        """Actual units -> coded units (low -> -1, high -> +1)."""
        return (np.asarray(actual, dtype=float) - self.centre) / self.half_range

    def decode(self, coded):
        """Coded units -> actual units."""
        return self.centre + self.half_range * np.asarray(coded, dtype=float)

    def to_dict(self) -> dict:
        return {"name": self.name, "low": self.low, "high": self.high}


def check_magnitude(what: str, *values: float, hint: str = "rescale it (choose other units)") -> None:
    """One line when a factor value reaches beyond +-MAX_FACTOR_MAGNITUDE (see there why)."""
    if max(map(abs, values)) > MAX_FACTOR_MAGNITUDE:
        raise RsmInputError(f"{what} reaches beyond +-{MAX_FACTOR_MAGNITUDE:g}; {hint}")


def parse_number(text: str, what: str) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise RsmInputError(f"{what}: {brief(text)} is not a number") from None
    except OverflowError:  # an int read from JSON or TOML that no float holds
        value = math.inf
    if not math.isfinite(value):
        raise RsmInputError(f"{what}: {brief(text)} is not a finite number")
    return value


def parse_factor(spec: str) -> Factor:
    """``NAME:LOW:HIGH`` -> Factor."""
    parts = spec.split(":")
    if len(parts) != 3:
        raise RsmInputError(f"factor {spec!r} must be NAME:LOW:HIGH, e.g. angle_deg:0:90")
    name, low, high = parts
    return Factor(name.strip(), parse_number(low, f"factor {name} low"), parse_number(high, f"factor {name} high"))


def parse_range(spec: str) -> Factor:
    """``NAME=LOW:HIGH`` (the form of ``rsm fit --range``) -> Factor."""
    if "=" not in spec:
        raise RsmInputError(f"range {spec!r} must be NAME=LOW:HIGH, e.g. twist_rad_s=0:3.14")
    name, rest = spec.split("=", 1)
    return parse_factor(f"{name}:{rest}")


def load_factors_toml(path: str | Path) -> list[Factor]:
    """Read factors from a TOML file with one table per factor::

        [factors.angle_deg]
        low = 0
        high = 90
    """
    from .io import read_text

    path = Path(path)
    try:
        data = tomllib.loads(read_text(path, "factor file"))
    except tomllib.TOMLDecodeError as exc:
        raise RsmInputError(f"factor file {path} is not valid TOML: {str(exc).splitlines()[0]}") from None
    except RecursionError:
        raise RsmInputError(f"factor file {path} nests too deep to read") from None
    table = data.get("factors")
    if not isinstance(table, dict) or not table:
        raise RsmInputError(f"factor file {path} has no [factors.NAME] tables")
    extra = sorted(set(data) - {"factors"})
    if extra:  # a misspelt table would otherwise be read as nothing
        raise RsmInputError(f"factor file {path}: unknown table or key {extra[0]!r} (only [factors.NAME] tables)")
    factors = []
    for name, spec in table.items():
        if not isinstance(spec, dict) or "low" not in spec or "high" not in spec:
            raise RsmInputError(f"factor file {path}: factor {name} needs low and high")
        unknown = sorted(set(spec) - {"low", "high"})
        if unknown:
            raise RsmInputError(f"factor file {path}: factor {name} has unknown key {unknown[0]!r} "
                                f"(a factor has low and high)")
        low, high = (_toml_number(spec[k], f"factor file {path}: factor {name} {k}") for k in ("low", "high"))
        factors.append(Factor(name, low, high))
    return factors


def _toml_number(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RsmInputError(f"{what} = {value!r} is not a number")
    return parse_number(value, what)


def sidecar_path(csv_path: str | Path) -> Path:
    """Where the factor ranges of a design CSV are kept: ``NAME.factors.json`` beside it."""
    csv_path = Path(csv_path)
    return csv_path.with_name(csv_path.stem + ".factors.json")


def write_sidecar(csv_path: str | Path, factors: list[Factor]) -> Path:
    """Write the sidecar in one rename, as every output (a link at its path is replaced, not
    written through: a hard link to an input stays the input)."""
    from .io import write_text_atomic

    return write_text_atomic(sidecar_path(csv_path),
                             json.dumps({"factors": [f.to_dict() for f in factors]}, indent=2) + "\n")


def is_sidecar(path: str | Path) -> bool:
    """True when ``path`` holds a factor sidecar as ``write_sidecar`` writes it (so a rerun may
    replace it; any other file at a sidecar's path needs --force)."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(data, dict) and set(data) == {"factors"} and isinstance(data["factors"], list)


def read_sidecar(csv_path: str | Path) -> list[Factor] | None:
    """The factors stored beside a CSV, or None when there is no sidecar."""
    from .io import check_unique_columns, read_json

    path = sidecar_path(csv_path)
    if not path.exists() and not path.is_symlink():
        return None
    data = read_json(path, "factor sidecar")
    items = data.get("factors") if isinstance(data, dict) else None
    if not isinstance(items, list) or not all(isinstance(d, dict) for d in items):
        raise RsmInputError(f"factor sidecar {path} is not a list of factors "
                            f'({{"factors": [{{"name": ..., "low": ..., "high": ...}}]}})')
    factors = []
    for i, d in enumerate(items):
        if not isinstance(d.get("name"), str):
            raise RsmInputError(f"factor sidecar {path}: factor {i + 1} has no name")
        low, high = (_toml_number(d.get(k), f"factor sidecar {path}: factor {d['name']} {k}")
                     for k in ("low", "high"))
        factors.append(Factor(d["name"], low, high))
    check_unique_columns([f.name for f in factors], f"factor sidecar {path}", "factor name")
    return factors


def factors_from_dicts(items) -> list[Factor]:
    return [Factor(d["name"], float(d["low"]), float(d["high"])) for d in items]
