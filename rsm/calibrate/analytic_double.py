"""A closed-form stand-in for the solver, for testing and benchmarking the calibration's statistics.

NOT a model of the apple: a cheap function of (angle, pull, twist) with the solver's outputs
(force_N, time_s, failure_displacement_mm) and a handful of effect parameters, each with an
off value at which it is absent, so that planted-effect and null-data experiments run in
milliseconds. The real solver goes through ``rsm.calibrate.solver_backend``.

Base model: an elliptic strength interaction between 0 deg (``strength_N``) and 90 deg
(``shear_ratio`` of it); the end moves at v_eff = pull + twist * ``lever_mm``; the layer fails
after ``failure_travel_mm`` (more at 90 deg), the fracture time is that travel over v_eff.
"""
from __future__ import annotations

import math

from .effects import Effect, EffectParameter
from .predict import PointwisePredictor

DEFAULTS = {
    "strength_N": 24.0, "shear_ratio": 0.45, "lever_mm": 10.0, "failure_travel_mm": 1.6,
    # effects, at their off values
    "rate_beta": 0.0, "dip_depth": 0.0, "twist_coupling_N_s": 0.0, "grip_compliance_mm_N": 0.0,
    "strength_scale": 1.0, "area_scale": 1.0, "tilt_free": 1.0,
}


def predict_point(params: dict, inputs) -> dict:
    p = {**DEFAULTS, **params}
    angle, pull, twist = inputs
    a = math.radians(angle)
    v_eff = pull + twist * p["lever_mm"]
    interaction = 1.0 / math.sqrt(math.cos(a) ** 2 + (math.sin(a) / p["shear_ratio"]) ** 2)
    force = p["strength_N"] * interaction
    force *= 1.0 + p["rate_beta"] * math.log1p(v_eff)                        # rate-dependent strength
    force *= 1.0 - p["dip_depth"] * math.exp(-(((angle - 60.0) / 20.0) ** 2))  # a minimum near 60 deg
    force += p["twist_coupling_N_s"] * twist * (0.5 + math.sin(a))           # twist loads the layer
    force *= p["strength_scale"] * p["area_scale"]                           # indistinguishable pair
    force *= 1.0 + 0.5 * (1.0 - p["tilt_free"]) * math.sin(2 * a) ** 2      # a held fruit stiffens mid angles
    travel = p["failure_travel_mm"] * (1.0 + 0.5 * math.sin(a) ** 2)
    time = (travel + p["grip_compliance_mm_N"] * force) / v_eff              # a series spring adds F*C
    return {"force_N": force, "time_s": time, "failure_displacement_mm": travel}


def predictor() -> PointwisePredictor:
    return PointwisePredictor(predict_point, {"force_N", "time_s", "failure_displacement_mm"})


def _one(name, param, low, high, off, meaning):
    return Effect(name, meaning, (EffectParameter(param, low, high, off),))


EFFECTS = {e.name: e for e in (
    _one("rate_strength", "rate_beta", 0.0, 0.5, 0.0, "layer strength grows with the log of the end speed"),
    _one("angle_dip", "dip_depth", 0.0, 0.6, 0.0, "the force has a minimum near 60 deg"),
    _one("twist_coupling", "twist_coupling_N_s", 0.0, 3.0, 0.0, "the twist loads the layer"),
    _one("grip_compliance", "grip_compliance_mm_N", 0.0, 0.2, 0.0, "a spring in series adds F*C to the travel"),
    _one("layer_strength", "strength_scale", 0.5, 2.0, 1.0, "the layer's strength differs by a factor"),
    _one("layer_area", "area_scale", 0.5, 2.0, 1.0, "the failing area differs by a factor"),
)}

# a discrete effect (kept out of EFFECTS, which benchmarks/bench_calibrate_core.py measures)
TILT_HELD = Effect("fruit_tilt", "the grip holds the fruit's attitude (0) or not (1)",
                   (EffectParameter("tilt_free", 0.0, 1.0, 1.0, choices=(0.0, 1.0)),))
