"""Measured data as a file: one CSV row per measured quantity, read into frozen dataclasses.

Columns (any order; a column given twice, or one not listed here, is an error):

========================  ========  ==========================================================
column                    needed    meaning
========================  ========  ==========================================================
angle_deg                 yes       angle of the pull to the fruit axis; empty only for an angle
                                    sweep quantity (``rsm.calibrate.quantities``)
pull_mm_s, twist_rad_s    yes       the motion's speeds
quantity                  yes       one of ``QUANTITIES`` (force_N, time_s, ...)
value                     yes       the measured value, in the quantity's unit
sd                        no        standard deviation of ONE measurement (> 0), when known
n                         no        how many measurements ``value`` is the mean of (whole, >= 1)
source                    yes       where the number comes from (paper section, lab book, ...)
group                     yes       rows held out together (one condition, one experiment)
setup                     no        a setup (rig) of the setups file; empty = the parameters as given
unit                      no        if given, must be the quantity's unit (a check, not a conversion)
note                      no        free text
*a solver parameter*      no        the specimen's own value (e.g. ``stalk_diameter_mm`` measured
                                    with calipers), for its row; empty = not known for that row
========================  ========  ==========================================================

A column named after a solver parameter (``solver/params.toml``'s or an effect's) is the
measured specimen's property: the row's solves take it over the parameters given and over the
row's setup (the specimen is what it is, whatever the rig or the fitted effects say), and an empty
cell leaves the row's parameter as given. Such columns are known only when the solver's parameters
are passed (``load_measurements`` does).

The standard error of a row's value is ``sd / sqrt(n)`` (``n`` = 1 when empty). Every
malformed cell is a one-line ``RsmInputError`` naming the file, the line and the column.
"""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..errors import RsmInputError
from ..io import csv_rows, read_text
from ..runs.paramfiles import Setup, default_setups_path, read_setups
from .quantities import QUANTITIES, SWEEP_ANGLES_DEG

INPUT_COLUMNS = ("angle_deg", "pull_mm_s", "twist_rad_s")
REQUIRED_COLUMNS = INPUT_COLUMNS + ("quantity", "value", "source", "group")
OPTIONAL_COLUMNS = ("sd", "n", "setup", "unit", "note")
# Every quantity is in N, s, mm, MPa or deg. A magnitude above LARGEST_VALUE or a standard error
# below SMALLEST_STANDARD_ERROR of the unit is a unit slip or a typo, and beyond them the
# weighted residual sums overflow a double.
LARGEST_VALUE = 1e12
SMALLEST_STANDARD_ERROR = 1e-12


@dataclass(frozen=True)
class Condition:
    """Where a quantity was measured: the motion and the rig. ``angle_deg`` is None for a sweep."""

    angle_deg: float | None
    pull_mm_s: float
    twist_rad_s: float
    setup: str | None = None
    params: tuple = ()        # the specimen's own parameters: sorted (name, value) pairs

    def inputs(self) -> dict:
        return {"angle_deg": self.angle_deg, "pull_mm_s": self.pull_mm_s, "twist_rad_s": self.twist_rad_s}

    def parameters(self) -> dict:
        """The specimen's parameters this row states (name -> value; empty if none)."""
        return dict(self.params)


@dataclass(frozen=True)
class Measurement:
    """One measured quantity at one condition."""

    line: int                 # line in the file (header = 1)
    condition: Condition
    quantity: str
    value: float
    sd: float | None          # of one measurement, in the quantity's unit
    n: int | None             # number of measurements averaged into ``value``
    source: str
    group: str
    note: str = ""

    @property
    def standard_error(self) -> float | None:
        """sd of ``value`` itself: sd / sqrt(n); None when the sd is not known."""
        if self.sd is None:
            return None
        return self.sd / math.sqrt(self.n or 1)


@dataclass(frozen=True)
class MeasurementSet:
    """The rows of one file and the setups they name."""

    path: str
    rows: tuple[Measurement, ...]
    setups: tuple[Setup, ...] = field(default=())

    def groups(self) -> tuple[str, ...]:
        """Group names in order of first appearance."""
        return tuple(dict.fromkeys(r.group for r in self.rows))

    def quantities(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(r.quantity for r in self.rows))

    def setup(self, name: str | None) -> Setup | None:
        if name is None:
            return None
        return {s.name: s for s in self.setups}[name]

    def select(self, *, quantities=None, groups=None, sources=None) -> "MeasurementSet":
        """The rows whose quantity, group and source are in the given collections (None = any)."""
        def keep(r):
            return ((quantities is None or r.quantity in quantities) and (groups is None or r.group in groups)
                    and (sources is None or r.source in sources))
        return replace(self, rows=tuple(r for r in self.rows if keep(r)))


def _number(text: str, where: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise RsmInputError(f"{where}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise RsmInputError(f"{where}: {text!r} is not a finite number")
    return value


def _whole(text: str, where: str) -> int:
    value = _number(text, where)
    if value != int(value) or value < 1:
        raise RsmInputError(f"{where}: {text!r} must be a whole number of measurements, at least 1")
    return int(value)


def parse_measurements(text: str, path: str = "<text>", setups: dict[str, Setup] | None = None,
                       parameters: dict | None = None) -> MeasurementSet:
    """Parse the CSV ``text``; ``setups`` (name -> Setup) are the setups the ``setup`` column may
    name; ``parameters`` (the solver's, name -> default) the specimen columns it may have."""
    rows = csv_rows(text, f"measurements {path}")
    if not rows:
        raise RsmInputError(f"measurements {path} are empty")
    header = [c.strip() for c in rows[0]]
    parameters = parameters or {}
    seen = set()
    for name in header:
        if name in seen:
            raise RsmInputError(f"measurements {path}: column {name!r} is given twice")
        seen.add(name)
        if name not in REQUIRED_COLUMNS + OPTIONAL_COLUMNS and name not in parameters:
            close = difflib.get_close_matches(name, [*REQUIRED_COLUMNS, *OPTIONAL_COLUMNS, *parameters], n=1)
            hint = (f"did you mean {close[0]!r}?" if close else f"expected {', '.join(REQUIRED_COLUMNS)} and "
                    f"optionally {', '.join(OPTIONAL_COLUMNS)}" + (" or a solver parameter" if parameters else ""))
            raise RsmInputError(f"measurements {path}: unknown column {name!r} ({hint})")
    specimen = [c for c in header if c not in REQUIRED_COLUMNS + OPTIONAL_COLUMNS]
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing:
        raise RsmInputError(f"measurements {path} lack the column {missing[0]!r}")
    if len(rows) == 1:
        raise RsmInputError(f"measurements {path} have no rows")
    setups = setups or {}
    out = []
    for lineno, raw in enumerate(rows[1:], start=2):
        where = f"measurements {path} line {lineno}"
        if len(raw) != len(header):
            raise RsmInputError(f"{where} has {len(raw)} fields, the header {len(header)}")
        cell = {name: value.strip() for name, value in zip(header, raw)}
        quantity = cell["quantity"]
        if quantity not in QUANTITIES:
            raise RsmInputError(f"{where}: unknown quantity {quantity!r} (known: {', '.join(QUANTITIES)})")
        spec = QUANTITIES[quantity]
        if cell["value"] == "":
            raise RsmInputError(f"{where}: the value is missing")
        value = _number(cell["value"], f"{where} value")
        if abs(value) > LARGEST_VALUE:
            raise RsmInputError(f"{where}: {quantity} = {value:g} is out of range (at most {LARGEST_VALUE:g} "
                                f"{spec.unit}; a unit slip?)")
        if not spec.sweep and value < 0:  # every point quantity is a largest magnitude or a time
            raise RsmInputError(f"{where}: {quantity} = {value:g} is negative")
        if spec.sweep and not SWEEP_ANGLES_DEG[0] <= value <= SWEEP_ANGLES_DEG[-1]:
            raise RsmInputError(f"{where}: {quantity} = {value:g} is outside the sweep's angles "
                                f"{SWEEP_ANGLES_DEG[0]:g}-{SWEEP_ANGLES_DEG[-1]:g}")
        for name in ("pull_mm_s", "twist_rad_s"):
            if cell[name] == "":
                raise RsmInputError(f"{where}: {name} is missing")
        pull = _number(cell["pull_mm_s"], f"{where} pull_mm_s")
        twist = _number(cell["twist_rad_s"], f"{where} twist_rad_s")
        if spec.sweep:
            if cell["angle_deg"] != "":
                raise RsmInputError(f"{where}: {quantity} is a property of the angle sweep; leave angle_deg empty")
            angle = None
        else:
            if cell["angle_deg"] == "":
                raise RsmInputError(f"{where}: angle_deg is missing")
            angle = _number(cell["angle_deg"], f"{where} angle_deg")
            if not 0 <= angle <= 180:
                raise RsmInputError(f"{where}: angle_deg = {angle:g} is outside 0-180")
        if pull < 0 or twist < 0:
            raise RsmInputError(f"{where}: pull_mm_s and twist_rad_s must not be negative")
        if pull == 0 and twist == 0:
            raise RsmInputError(f"{where}: pull_mm_s = twist_rad_s = 0 applies no load")
        sd = None
        if cell.get("sd", ""):
            sd = _number(cell["sd"], f"{where} sd")
            if sd < 0:
                raise RsmInputError(f"{where}: sd = {sd:g} is negative")
            if sd == 0:
                raise RsmInputError(f"{where}: sd = 0 would give the row infinite weight; leave it empty if unknown")
        n = _whole(cell["n"], f"{where} n") if cell.get("n", "") else None
        setup = cell.get("setup", "") or None
        if setup is not None and setup not in setups:
            known = ", ".join(sorted(setups)) or "none"
            raise RsmInputError(f"{where}: unknown setup {setup!r} (the setups file defines {known})")
        unit = cell.get("unit", "")
        if unit and unit != spec.unit:
            raise RsmInputError(f"{where}: unit {unit!r} is not {quantity}'s unit {spec.unit!r}")
        for name in ("source", "group"):
            if cell[name] == "":
                raise RsmInputError(f"{where}: {name} is missing")
        own = {}
        for name in specimen:
            if cell[name] != "":
                own[name] = cell[name] if isinstance(parameters[name], str) else _number(cell[name], f"{where} {name}")
        out.append(Measurement(lineno, Condition(angle, pull, twist, setup, tuple(sorted(own.items()))), quantity,
                               value, sd, n,
                               cell["source"], cell["group"], cell.get("note", "")))
    used = {r.condition.setup for r in out} - {None}
    return MeasurementSet(str(path), tuple(out), tuple(setups[name] for name in sorted(used)))


def load_measurements(path: str | Path, setups_path: str | Path | None = None,
                      defaults: dict | None = None) -> MeasurementSet:
    """Read a measurement file. Its setups come from ``setups_path`` (default: the shipped
    ``rsm/data/bao2024/bao2024_setups.toml``), checked against the solver's ``defaults``
    (default: ``solver.load_params()``), and are read only when the file names any; the defaults' names
    are the specimen columns the file may have."""
    path = Path(path)
    text = read_text(path, "measurements")  # a folder, a missing file, not UTF-8: one line, as for every input
    if defaults is None:
        import dataclasses

        from solver.params import load_params
        defaults = dataclasses.asdict(load_params())
    setups = None
    if _names_setups(text, f"measurements {path}") or setups_path is not None:
        setups = read_setups(setups_path if setups_path is not None else default_setups_path(), defaults)
    return parse_measurements(text, str(path), setups, defaults)


def _names_setups(text: str, name: str) -> bool:
    rows = csv_rows(text, name)
    if not rows or "setup" not in [c.strip() for c in rows[0]]:
        return False
    i = [c.strip() for c in rows[0]].index("setup")
    return any(len(r) > i and r[i].strip() for r in rows[1:])
