"""The solver's public contract: inputs, results and errors.

``rsm run`` depends on this module only (through ``solver.simulate``); the physics lives
in the other modules of this package.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

# Names of the load-case inputs, which are also the design's factor names, and of the responses
# (RunResult's fields) that rsm.runs records: how rsm.runs learns this solver's names.
INPUT_NAMES = ("angle_deg", "pull_mm_s", "twist_rad_s")
OUTPUT_NAMES = ("force_N", "time_s")
FIDELITIES = ("coarse", "default", "fine")
STATUSES = ("ok", "no_separation", "no_load", "failed")
# What became of the pick (solver/README.md, "Outcome of a pick"): the layer separated with the
# stalk intact, the stalk broke first, or nothing separated within t_max_s. "" when there was no
# pick to judge (status no_load or failed).
OUTCOMES = ("detached", "stalk_broken", "no_separation")

# Upper limits of the speeds, so that no input makes a run's work unbounded (at 1e300 mm/s the
# step size underflows and a run never ends). 1000 mm/s (1 m/s) is faster than any picking
# end effector pulls and 100x the paper's fastest pull (10 mm/s); 1000 rad/s (~9,500 rpm) is
# 300x its fastest twist (3.14 rad/s). The model is quasi-static (no inertia), so it has nothing
# to say beyond these anyway. At the limits a run takes 1-6 s (default fidelity): the number of steps
# is set by the travel per step, not by the speed.
MAX_PULL_MM_S = 1000.0
MAX_TWIST_RAD_S = 1000.0


class SolverInputError(ValueError):
    """A physically impossible or unknown input; the message is one line naming the value."""


def shown(value: float) -> str:
    """A number for an error message: as ``:g`` writes it unless that rounds it (1000.0001 would
    read 1000 beside a limit of 1000), then every digit it has."""
    short = f"{value:g}"
    return short if float(short) == value else repr(float(value))


@dataclass(frozen=True)
class LoadCase:
    """One picking motion: the end-effector axis at ``angle_deg`` to the fruit axis,
    pulled along that axis at ``pull_mm_s`` and twisted about it at ``twist_rad_s``."""

    angle_deg: float
    pull_mm_s: float
    twist_rad_s: float

    def __post_init__(self):
        for name in INPUT_NAMES:
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise SolverInputError(f"{name} = {value!r} is not a finite number")
        if not 0.0 <= self.angle_deg <= 180.0:
            raise SolverInputError(f"angle_deg = {self.angle_deg:g} is outside 0-180")
        if self.pull_mm_s < 0:
            raise SolverInputError(f"pull_mm_s = {self.pull_mm_s:g} is negative")
        if self.twist_rad_s < 0:
            raise SolverInputError(f"twist_rad_s = {self.twist_rad_s:g} is negative")
        if self.pull_mm_s > MAX_PULL_MM_S:
            raise SolverInputError(f"pull_mm_s = {shown(self.pull_mm_s)} is above the limit of {MAX_PULL_MM_S:g} mm/s")
        if self.twist_rad_s > MAX_TWIST_RAD_S:
            raise SolverInputError(f"twist_rad_s = {shown(self.twist_rad_s)} is above the limit of "
                                   f"{MAX_TWIST_RAD_S:g} rad/s")


INPUT_TYPE = LoadCase  # what simulate's first argument is made with (checks the inputs)


@dataclass(frozen=True)
class RunResult:
    """What one solver run returns. Responses are None unless status is ``ok``.

    Status ``ok`` means the pick ended (``outcome`` detached or stalk_broken): the responses are
    then the largest force through the layer and the time until the layer separated or the stalk
    broke, whichever ended the pick."""

    status: str                                   # one of STATUSES
    force_N: float | None = None                  # max resultant force through the layer before the pick ended
    time_s: float | None = None                   # first load to full separation (or to the stalk's break)
    reason: str = ""                              # why, when status is not ok
    t_s: tuple[float, ...] = ()                   # history time stamps
    force_history_N: tuple[float, ...] = ()       # |resultant force| through the layer
    torque_history_Nmm: tuple[float, ...] = ()    # |resultant moment| through the layer
    energies_Nmm: dict = field(default_factory=dict)  # external, elastic, plastic, dissipated, viscous
    info: dict = field(default_factory=dict)      # steps, Newton iterations, wall time, ...
    outcome: str = ""                             # one of OUTCOMES, "" for no_load and failed
