"""Solver parameters: the frozen, flat, JSON-serialisable ``SolverParams`` and its loader.

Defaults come from ``solver/params.toml`` (paper values with their sources, and the model's
own numerical and uncertain parameters) and, for the parameters a physics effect declares, from
the effect's module (solver.effects: its ``off`` value, with its bounds checked here).
"""
from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from importlib import resources

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from . import effects
from .interface import SolverInputError, shown

MIXED_MODE_LAWS = ("power", "bk")


def _with_effect_parameters(cls):
    """Add every effect-declared parameter (solver.effects) as a float field after the base ones."""
    for spec in effects.declared_parameters():
        if spec.field in cls.__annotations__:  # pragma: no cover - a packaging mistake
            raise RuntimeError(f"effect parameter {spec.field} clashes with a base parameter")
        cls.__annotations__[spec.field] = "float"
    return cls


@dataclass(frozen=True)
@_with_effect_parameters
class SolverParams:
    """All model parameters (units in the names; stresses in MPa = N/mm2, energies in N/mm); the
    fields listed here and, after them, those the physics effects declare (solver.effects)."""

    stalk_length_mm: float
    stalk_diameter_mm: float
    branch_diameter_mm: float
    branch_half_length_mm: float
    fruit_axial_diameter_mm: float
    joint_offset_mm: float
    stalk_elastic_modulus_MPa: float
    stalk_shear_modulus_MPa: float
    stalk_yield_stress_MPa: float
    stalk_failure_stress_MPa: float
    stalk_hardening_modulus_MPa: float
    shear_correction: float
    branch_elastic_modulus_MPa: float
    branch_shear_modulus_MPa: float
    layer_normal_strength_MPa: float
    layer_shear_strength_MPa: float
    layer_mode1_energy_N_mm: float
    layer_mode2_energy_N_mm: float
    penalty_alpha: float
    penalty_thickness_mm: float
    mixed_mode_law: str
    power_law_exponent: float
    bk_exponent: float
    viscosity_s: float
    separation_damage: float
    separation_stiffness_fraction: float
    azimuth_deg: float
    fruit_tilt_free: float
    t_max_s: float
    step_scale: float
    newton_tol: float

    @property
    def penalty_N_mm3(self) -> float:
        """Penalty stiffness of the layer per unit area, K = alpha E / t (N/mm^3)."""
        return self.penalty_alpha * self.stalk_elastic_modulus_MPa / self.penalty_thickness_mm


# Values that must be strictly positive (geometry, materials, numerics).
_POSITIVE = {
    "stalk_length_mm", "stalk_diameter_mm", "branch_diameter_mm", "branch_half_length_mm",
    "fruit_axial_diameter_mm", "stalk_elastic_modulus_MPa", "stalk_shear_modulus_MPa",
    "stalk_yield_stress_MPa", "stalk_failure_stress_MPa", "shear_correction",
    "branch_elastic_modulus_MPa", "branch_shear_modulus_MPa", "layer_normal_strength_MPa",
    "layer_shear_strength_MPa", "layer_mode1_energy_N_mm", "layer_mode2_energy_N_mm",
    "penalty_alpha", "penalty_thickness_mm", "power_law_exponent", "bk_exponent", "t_max_s",
    "step_scale", "newton_tol", "separation_damage", "separation_stiffness_fraction",
}
_NON_NEGATIVE = {"joint_offset_mm", "stalk_hardening_modulus_MPa", "viscosity_s"}


@functools.lru_cache(maxsize=1)
def _parsed_defaults() -> tuple:
    # parsed once per process: a population campaign loads parameters for thousands of apples
    text = (resources.files("solver") / "params.toml").read_text()
    flat = {}
    for value in tomllib.loads(text).values():
        flat.update(value)
    return tuple(flat.items())


def _toml_defaults() -> dict:
    return dict(_parsed_defaults())


def _check_geometry(values: dict) -> None:
    """The model's geometry must be one it describes (solver/structure.py): the stalk and the
    branch are beams, so each is longer than it is thick; the stalk's end sits on the fruit's axis,
    so the fruit is thicker than the stalk; the layer is on or inside the branch (its offset below
    the branch axis at most one radius: beyond, a rigid arm would hold it in the air). Outside
    these a run would still give numbers, of no structure (a 0.01 mm stalk gave 0.82 N)."""
    stalk_l, stalk_d = values["stalk_length_mm"], values["stalk_diameter_mm"]
    if stalk_l < stalk_d:
        raise SolverInputError(f"stalk_length_mm = {stalk_l:g} is less than stalk_diameter_mm = {stalk_d:g}: "
                               "the stalk is a beam, longer than it is thick")
    half, branch_d = values["branch_half_length_mm"], values["branch_diameter_mm"]
    if half < branch_d:
        raise SolverInputError(f"branch_half_length_mm = {half:g} is less than branch_diameter_mm = {branch_d:g}: "
                               "the branch either side of the joint is a beam, longer than it is thick")
    if stalk_d >= values["fruit_axial_diameter_mm"]:
        raise SolverInputError(f"stalk_diameter_mm = {stalk_d:g} is not less than fruit_axial_diameter_mm = "
                               f"{values['fruit_axial_diameter_mm']:g}: the stalk sits on the fruit")
    if values["joint_offset_mm"] > 0.5 * branch_d:
        raise SolverInputError(f"joint_offset_mm = {values['joint_offset_mm']:g} is more than the branch's radius "
                               f"({0.5 * branch_d:g} mm): the layer would sit off the branch (at most one radius, "
                               "the default: the branch's surface)")


def _check(values: dict) -> None:
    for name in _POSITIVE:
        if not values[name] > 0:
            raise SolverInputError(f"{name} = {values[name]:g} must be positive")
    for name in _NON_NEGATIVE:
        if not values[name] >= 0:
            raise SolverInputError(f"{name} = {values[name]:g} must not be negative")
    _check_geometry(values)
    if values["mixed_mode_law"] not in MIXED_MODE_LAWS:
        raise SolverInputError(f"mixed_mode_law = {values['mixed_mode_law']!r} is not one of {', '.join(MIXED_MODE_LAWS)}")
    if values["stalk_failure_stress_MPa"] < values["stalk_yield_stress_MPa"]:
        raise SolverInputError("stalk_failure_stress_MPa must not be below stalk_yield_stress_MPa")
    if not values["separation_damage"] < 1 or not values["separation_stiffness_fraction"] < 1:
        raise SolverInputError("separation_damage and separation_stiffness_fraction must be below 1")
    if values["fruit_tilt_free"] not in (0.0, 1.0):
        raise SolverInputError(f"fruit_tilt_free = {values['fruit_tilt_free']:g} must be 0 or 1")
    if values["step_scale"] > 4:
        raise SolverInputError(f"step_scale = {values['step_scale']:g} must be at most 4")
    for spec in effects.declared_parameters():
        value = values[spec.field]
        if not spec.low <= value <= spec.high or (spec.choices and value not in spec.choices):
            unit = f" {spec.unit}" if spec.unit else ""
            raise SolverInputError(f"{spec.field} = {shown(value)} is outside its physical bounds "
                                   f"[{spec.low:g}, {spec.high:g}]{unit} (solver/effects)")


def load_params(overrides: dict | None = None) -> SolverParams:
    """Defaults from solver/params.toml with ``overrides`` (name -> value) applied; unless given,
    ``joint_offset_mm`` is one branch radius (``branch_diameter_mm`` / 2, after the overrides).

    Raises SolverInputError (one line naming the value) for an unknown name, a value of the
    wrong type, or a non-positive geometry/material value.
    """
    values = {spec.field: spec.off for spec in effects.declared_parameters()}
    values.update(_toml_defaults())
    fields = {f.name: f.type for f in dataclasses.fields(SolverParams)}
    for name, value in (overrides or {}).items():
        if name not in fields:
            raise SolverInputError(f"unknown solver parameter {name!r}")
        if name == "mixed_mode_law":
            values[name] = str(value)
            continue
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise SolverInputError(f"{name} = {value!r} is not a number") from None
        if not math.isfinite(number):
            raise SolverInputError(f"{name} = {value!r} is not a finite number")
        values[name] = number
    if "joint_offset_mm" not in values:
        # the model's geometry (params.toml): the layer on the branch surface, one radius below the axis
        values["joint_offset_mm"] = 0.5 * float(values["branch_diameter_mm"])
    missing = set(fields) - set(values)
    if missing:  # pragma: no cover - params.toml and the dataclass out of step
        raise SolverInputError(f"solver/params.toml lacks {', '.join(sorted(missing))}")
    unknown = set(values) - set(fields)
    if unknown:  # pragma: no cover
        raise SolverInputError(f"solver/params.toml has unknown {', '.join(sorted(unknown))}")
    for name, typ in fields.items():
        if name != "mixed_mode_law":
            values[name] = float(values[name])
    _check(values)
    return SolverParams(**values)


def load_params_file(path, overrides: dict | None = None) -> SolverParams:
    """Parameters from a file in the format of solver/params.toml (sections for reading only,
    every key a flat field), over the defaults, with ``overrides`` on top. A key given twice, a
    file that is not TOML, or any value load_params refuses raises a one-line SolverInputError."""
    from pathlib import Path

    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise SolverInputError(f"cannot read parameter file {path}: {exc.strerror or exc}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise SolverInputError(f"parameter file {path} is not valid TOML: {str(exc).splitlines()[0]}") from None
    flat = {}
    for key, value in data.items():
        for name, item in (value.items() if isinstance(value, dict) else ((key, value),)):
            if name in flat:
                raise SolverInputError(f"parameter file {path}: {name} is given twice")
            flat[name] = item
    return load_params({**flat, **(overrides or {})})
