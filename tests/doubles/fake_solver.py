"""A deterministic test double with the solver's interface (``simulate``, ``load_params``,
``SOLVER_VERSION`` and the solver's input and output names), whose responses come from real floating-point work (time stepping and
small dense solves), so bit-for-bit comparisons across executors mean something.

Faults are injected through parameters (so they are part of the run key, like any parameter):
``raise_at_angle_deg``, ``hang_at_angle_deg``, ``crash_at_angle_deg`` (the process exits),
``no_sep_at_angle_deg``, ``flaky_dir`` (the first attempt at each load case fails), ``sleep_s``
(every run sleeps first), and ``log_dir`` (each call appends a line: an independent count of solves).
"""
from __future__ import annotations

import dataclasses
import math
import os
import time
from dataclasses import dataclass

import numpy as np

from solver.interface import INPUT_NAMES, INPUT_TYPE, OUTPUT_NAMES, LoadCase, RunResult, SolverInputError  # noqa: F401

SOLVER_VERSION = "fake-1"
STEPS = {"coarse": 150, "default": 600, "fine": 2400}


@dataclass(frozen=True)
class FakeParams:
    stiffness_N_mm: float = 15.5
    strength_N: float = 24.5
    viscosity_s: float = 1e-3
    stalk_strength_N: float = 1e9          # a peak force above it is reported as outcome stalk_broken
    sleep_s: float = 0.0
    raise_at_angle_deg: float = -1.0
    hang_at_angle_deg: float = -1.0
    crash_at_angle_deg: float = -1.0
    no_sep_at_angle_deg: float = -1.0
    flaky_dir: str = ""
    log_dir: str = ""


def load_params(overrides: dict | None = None) -> FakeParams:
    overrides = dict(overrides or {})
    names = {f.name for f in dataclasses.fields(FakeParams)}
    for name in overrides:
        if name not in names:
            raise SolverInputError(f"unknown solver parameter {name!r}")
    return dataclasses.replace(FakeParams(), **overrides)


def _case_tag(inputs: LoadCase) -> str:
    return f"{inputs.angle_deg!r}_{inputs.pull_mm_s!r}_{inputs.twist_rad_s!r}"


def simulate(inputs: LoadCase, params: FakeParams | None = None, fidelity: str = "default") -> RunResult:
    params = params or load_params()
    angle = inputs.angle_deg
    if params.log_dir:
        with open(os.path.join(params.log_dir, f"solve-{os.getpid()}.log"), "a") as fh:
            fh.write(_case_tag(inputs) + "\n")
    if params.sleep_s:
        time.sleep(params.sleep_s)
    if angle == params.raise_at_angle_deg:
        raise RuntimeError(f"injected failure at angle {angle:g}")
    if angle == params.hang_at_angle_deg:
        time.sleep(3600)
    if angle == params.crash_at_angle_deg:
        os._exit(3)
    if params.flaky_dir:
        marker = os.path.join(params.flaky_dir, _case_tag(inputs))
        if not os.path.exists(marker):
            open(marker, "w").close()
            raise RuntimeError("flaky: first attempt fails")
    if inputs.pull_mm_s == 0 and inputs.twist_rad_s == 0:
        return RunResult("no_load", reason="neither pulled nor twisted")
    if angle == params.no_sep_at_angle_deg:
        return RunResult("no_separation", reason="the layer did not separate within the simulated time",
                         outcome="no_separation")

    # A damped spring pulled at a speed that depends on the load case, with a small dense
    # solve every step: enough floating-point work that round-off depends on operation order.
    n = STEPS[fidelity]
    c = math.cos(math.radians(angle))
    v = 0.5 + inputs.pull_mm_s * (0.6 + 0.4 * c * c) + 1.3 * inputs.twist_rad_s
    t_end = 4.0 * params.strength_N / (params.stiffness_N_mm * v)
    dt = t_end / n
    rng = np.random.default_rng(int(1000 * angle + 10 * inputs.pull_mm_s + inputs.twist_rad_s))
    a = rng.standard_normal((8, 8))
    m = a @ a.T + 8 * np.eye(8)
    x, force, t = np.zeros(8), 0.0, 0.0
    ts, fs, qs = [], [], []
    damage = 0.0
    for _ in range(n):
        t += dt
        b = np.full(8, params.stiffness_N_mm * v * t) + np.sin(x)
        x = np.linalg.solve(m, b)
        stretch = float(np.sum(x)) / 8
        force = (1 - damage) * params.stiffness_N_mm * stretch * (1 + params.viscosity_s * v / max(dt, 1e-12) * 1e-3)
        damage = min(1.0, max(damage, force / params.strength_N - 0.5))
        ts.append(t)
        fs.append(force)
        qs.append(force * 1.35 * abs(math.sin(math.radians(angle))))
        if damage >= 1.0:
            break
    peak = max(fs)
    outcome = "stalk_broken" if peak > params.stalk_strength_N else "detached"
    return RunResult("ok", outcome=outcome, force_N=peak, time_s=t, t_s=tuple(ts), force_history_N=tuple(fs),
                     torque_history_Nmm=tuple(qs), energies_Nmm={"external": float(np.trapezoid(fs, ts) * v)},
                     info={"steps": len(ts), "omp_threads": os.environ.get("OMP_NUM_THREADS"),
                           "openblas_threads": os.environ.get("OPENBLAS_NUM_THREADS")})
