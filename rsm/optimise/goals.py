"""Goals and bounds of a desirability optimisation, and the parsing of their CLI forms.

A goal is on a response or a factor and has a kind (``minimize``, ``maximize``, ``target``,
``in_range``, or on a factor ``equal``: held at one value, Design-Expert's "is equal to"), lower and upper limits (and a target) in that variable's own units, shape weights
(``weight_low`` is r1, the weight below a target; ``weight_high`` is r2; ``minimize`` and
``maximize`` use ``weight_low`` as their single weight r) and an importance 1-5.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..errors import RsmInputError
from ..factors import check_magnitude, parse_number
from ..format import brief
from . import desirability as dfun

KINDS = ("minimize", "maximize", "target", "in_range", "equal")
ALIASES = {"min": "minimize", "minimise": "minimize", "minimize": "minimize",
           "max": "maximize", "maximise": "maximize", "maximize": "maximize",
           "target": "target", "in_range": "in_range", "range": "in_range", "inrange": "in_range",
           "equal": "equal", "equal_to": "equal", "eq": "equal"}
# An ``equal`` goal holds its factor at one value: the search leaves that coordinate out
# (rsm.optimise.search); its d is a 0/1 gate, 1 within this fraction of the factor's fitted range
# of the value (round-off of coding and decoding; an --at point elsewhere gets d = 0).
EQUAL_TOLERANCE = 1e-6
WEIGHT_MIN, WEIGHT_MAX = 0.1, 10.0  # Design-Expert's range for the shape weights
IMPORTANCE_MIN, IMPORTANCE_MAX = 1, 5


MIN_GOAL_RANGE = 1e-30  # d = (y - L) / (U - L): a narrower range overflows the division


@dataclass(frozen=True)
class Goal:
    """One goal; limits in the units of the variable ``name``."""

    name: str
    kind: str
    lower: float
    upper: float
    target: float | None = None
    weight_low: float = 1.0
    weight_high: float = 1.0
    importance: int = 3
    on_factor: bool = False

    def __post_init__(self):
        if self.kind not in KINDS:
            raise RsmInputError(f"goal {self.name}: kind must be one of {', '.join(KINDS)}, not {self.kind!r}")
        for what, v in (("lower", self.lower), ("upper", self.upper)):
            if not math.isfinite(v):
                raise RsmInputError(f"goal {self.name}: {what} limit must be a finite number")
        if not self.lower < self.upper:
            raise RsmInputError(f"goal {self.name}: lower limit ({self.lower:g}) must be below the upper limit "
                                f"({self.upper:g})")
        width = self.upper - self.lower
        if not (math.isfinite(width) and width >= MIN_GOAL_RANGE
                and width > 1e-12 * max(abs(self.lower), abs(self.upper))):
            raise RsmInputError(f"goal {self.name}: the range {self.lower:g}:{self.upper:g} is too narrow or too wide "
                                f"to compute a desirability in floating point")
        if self.kind == "equal":
            if self.target is None or not math.isfinite(self.target) or not self.lower < self.target < self.upper:
                raise RsmInputError(f"goal {self.name}: an equal goal needs a finite value inside its tolerance")
        elif self.kind == "target":
            if self.target is None or not math.isfinite(self.target):
                raise RsmInputError(f"goal {self.name}: a target goal needs a finite target value")
            if not self.lower < self.target < self.upper:
                raise RsmInputError(f"goal {self.name}: target ({self.target:g}) must lie strictly between "
                                    f"lower ({self.lower:g}) and upper ({self.upper:g}); use min or max for a "
                                    f"one-sided goal")
        elif self.target is not None:
            raise RsmInputError(f"goal {self.name}: only a target goal takes a target value")
        for what, w in (("weight", self.weight_low), ("weight", self.weight_high)):
            if not (WEIGHT_MIN <= w <= WEIGHT_MAX):
                raise RsmInputError(f"goal {self.name}: {what} {w:g} is outside {WEIGHT_MIN:g}-{WEIGHT_MAX:g}")
        if (isinstance(self.importance, bool) or int(self.importance) != self.importance
                or not IMPORTANCE_MIN <= self.importance <= IMPORTANCE_MAX):
            raise RsmInputError(f"goal {self.name}: importance must be a whole number from {IMPORTANCE_MIN} "
                                f"to {IMPORTANCE_MAX}, not {self.importance!r}")

    @property
    def counted(self) -> bool:
        """Whether the goal counts in D's exponent sum (``in_range`` and ``equal`` goals do not:
        they are gates)."""
        return self.kind not in ("in_range", "equal")

    @property
    def gated(self) -> bool:
        """Whether the goal multiplies D as a 0/1 gate (``in_range``, ``equal``)."""
        return not self.counted

    def desirability(self, y) -> np.ndarray:
        if self.kind == "minimize":
            return dfun.minimize(y, self.lower, self.upper, self.weight_low)
        if self.kind == "maximize":
            return dfun.maximize(y, self.lower, self.upper, self.weight_low)
        if self.kind == "target":
            return dfun.target(y, self.lower, self.target, self.upper, self.weight_low, self.weight_high)
        return dfun.in_range(y, self.lower, self.upper)

    def violation(self, y) -> np.ndarray:
        return dfun.violation(y, self.kind, self.lower, self.upper)

    def margin(self, y) -> np.ndarray:
        return dfun.margin(y, self.kind, self.lower, self.upper, self.target)

    def to_dict(self) -> dict:
        out = {"name": self.name, "on": "factor" if self.on_factor else "response", "goal": self.kind,
               "lower": self.lower, "upper": self.upper}
        if self.kind == "equal":
            out["value"] = self.target
        elif self.kind == "target":
            out["target"] = self.target
            out["weight_low"], out["weight_high"] = self.weight_low, self.weight_high
        elif self.kind != "in_range":
            out["weight"] = self.weight_low
        out["importance"] = int(self.importance)
        out["counted_in_D"] = self.counted
        return out

    @classmethod
    def from_dict(cls, d: dict) -> "Goal":
        weight = float(d.get("weight", 1.0))
        target = d.get("value") if d.get("goal") == "equal" else d.get("target")
        return cls(str(d["name"]), str(d["goal"]), float(d["lower"]), float(d["upper"]),
                   None if target is None else float(target), float(d.get("weight_low", weight)),
                   float(d.get("weight_high", weight)), int(d.get("importance", 3)), d.get("on") == "factor")

    def with_param(self, param: str, value: float) -> "Goal":
        """A copy with one parameter changed (for sweeps); validated like any goal. An equal
        goal's ``value`` moves its tolerance band with it."""
        if self.kind == "equal":
            if param != "value":
                raise RsmInputError(f"goal {self.name}: an equal goal has only a value to change")
            shift = float(value) - self.target
            return replace(self, target=float(value), lower=self.lower + shift, upper=self.upper + shift)
        if param == "value":
            raise RsmInputError(f"goal {self.name}: only an equal goal has a value; its goal is {self.kind}")
        if param in ("lower", "upper", "target"):
            return replace(self, **{param: float(value)})
        if param == "weight":
            return replace(self, weight_low=float(value), weight_high=float(value))
        if param in ("weight_low", "weight_high"):
            return replace(self, **{param: float(value)})
        if param == "importance":
            if float(value) != int(round(float(value))):
                raise RsmInputError(f"goal {self.name}: importance must be whole numbers, got {value:g}")
            return replace(self, importance=int(round(float(value))))
        raise RsmInputError(f"unknown goal parameter {param!r}")


@dataclass(frozen=True)
class Bound:
    """Search limits of one factor, in its actual units."""

    name: str
    low: float
    high: float

    def __post_init__(self):
        if not (math.isfinite(self.low) and math.isfinite(self.high)):
            raise RsmInputError(f"bound {self.name}: limits must be finite numbers")
        if not self.low < self.high:
            raise RsmInputError(f"bound {self.name}: lower ({self.low:g}) must be below upper ({self.high:g})")

    def to_dict(self) -> dict:
        return {"name": self.name, "low": self.low, "high": self.high}

    @classmethod
    def from_dict(cls, d: dict) -> "Bound":
        return cls(str(d["name"]), float(d["low"]), float(d["high"]))


def _split_assignment(spec: str, what: str, example: str) -> tuple[str, str]:
    if "=" not in spec:
        raise RsmInputError(f"{what} {spec!r} must be NAME=..., e.g. {example}")
    name, rest = spec.split("=", 1)
    name = name.strip()
    if not name:
        raise RsmInputError(f"{what} {spec!r} has no name before '=', e.g. {example}")
    return name, rest.strip()


def parse_goal(spec: str) -> tuple[str, str, float | None, float | None, float | None]:
    """``NAME=min:LOW:HIGH``, ``NAME=max:LOW:HIGH``, ``NAME=in_range:LOW:HIGH``,
    ``NAME=target:LOW:TARGET:HIGH`` or ``NAME=equal:VALUE`` (a factor held at VALUE; its limits are
    None, its tolerance band filled in by build_optimisation_problem) -> (name, kind, lower, upper,
    target), an equal goal's value as its target. Without the limits
    (``NAME=min``, ``NAME=target:TARGET``) lower and upper are None: Design-Expert's defaults, the
    response's observed range or the factor's fitted range, are filled in by
    build_optimisation_problem."""
    example = "force_N=min:5:15 or time_s=target:0.7:1.0:1.3"
    name, rest = _split_assignment(spec, "goal", example)
    parts = [p.strip() for p in rest.split(":")]
    kind = ALIASES.get(parts[0].lower())
    if kind is None:
        raise RsmInputError(f"goal {spec!r}: unknown goal {parts[0]!r} (use min, max, target, in_range or equal)")
    if kind == "equal":
        if len(parts) != 2:
            raise RsmInputError(f"goal {spec!r} must be NAME=equal:VALUE")
        return name, kind, None, None, parse_number(parts[1], f"goal {name}")
    want = (4, 2) if kind == "target" else (3, 1)
    if len(parts) not in want:
        form = "target:LOW:TARGET:HIGH (or target:TARGET)" if kind == "target" else f"{parts[0]}:LOW:HIGH (or {parts[0]})"
        raise RsmInputError(f"goal {spec!r} must be NAME={form}")
    nums = [parse_number(p, f"goal {name}") for p in parts[1:]]
    if kind == "target":
        return (name, kind, nums[0], nums[2], nums[1]) if len(nums) == 3 else (name, kind, None, None, nums[0])
    return (name, kind, nums[0], nums[1], None) if nums else (name, kind, None, None, None)


def parse_weight(spec: str) -> tuple[str, float, float]:
    """``NAME=R`` (both sides) or ``NAME=R1:R2`` (target: below, above) -> (name, r1, r2)."""
    name, rest = _split_assignment(spec, "weight", "time_s=2 or time_s=1:3")
    parts = rest.split(":")
    if len(parts) == 1:
        w = parse_number(parts[0], f"weight of {name}")
        return name, w, w
    if len(parts) == 2:
        return name, parse_number(parts[0], f"weight of {name}"), parse_number(parts[1], f"weight of {name}")
    raise RsmInputError(f"weight {spec!r} must be NAME=R or NAME=R1:R2")


def parse_importance(spec: str) -> tuple[str, int]:
    name, rest = _split_assignment(spec, "importance", "force_N=3")
    value = parse_number(rest, f"importance of {name}")
    if value != int(value) or not IMPORTANCE_MIN <= value <= IMPORTANCE_MAX:
        raise RsmInputError(f"importance of {name} must be a whole number from 1 to 5, not {rest!r}")
    return name, int(value)


def parse_bound(spec: str) -> Bound:
    """``NAME=LOW:HIGH`` -> Bound."""
    name, rest = _split_assignment(spec, "bound", "twist_rad_s=0:1.57")
    parts = rest.split(":")
    if len(parts) != 2:
        raise RsmInputError(f"bound {spec!r} must be NAME=LOW:HIGH, e.g. twist_rad_s=0:1.57")
    return Bound(name, parse_number(parts[0], f"bound {name} low"), parse_number(parts[1], f"bound {name} high"))


def parse_point(spec: str, factor_names: list[str]) -> dict[str, float]:
    """``angle_deg=58.4,pull_mm_s=3,twist_rad_s=2.115`` -> {factor: value}; every factor once."""
    values: dict[str, float] = {}
    for item in spec.split(","):
        item = item.strip()
        if not item:
            continue
        name, rest = _split_assignment(item, "point", "angle_deg=58.4,pull_mm_s=3,twist_rad_s=2.115")
        if name not in factor_names:
            raise RsmInputError(f"point {brief(spec)}: unknown factor {name!r} (factors: {', '.join(factor_names)})")
        if name in values:
            raise RsmInputError(f"point {brief(spec)}: factor {name} is given twice")
        values[name] = parse_number(rest, f"point {name}")
        check_magnitude(f"point {name} = {values[name]:g}", values[name],  # no factor range reaches there
                        hint="no factor's range can reach there")
    missing = [n for n in factor_names if n not in values]
    if missing:
        raise RsmInputError(f"point {brief(spec)}: missing factor(s) {', '.join(missing)}")
    return values
