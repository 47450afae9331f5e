"""The measured quantities a data file may name: what each is, in which unit, how it is predicted.

A quantity is either a **point** quantity, measured at one condition (``angle_deg``,
``pull_mm_s``, ``twist_rad_s``), or an **angle sweep** quantity, a property of the curve over
``SWEEP_ANGLES_DEG`` at the row's pull and twist (its ``angle_deg`` cell is left empty).
"""
from __future__ import annotations

from dataclasses import dataclass

# Both of the paper's angle sweeps (Sections 2.7.2-2.7.3, the FE model; Section 3.2, the lab's
# "10 angles x 3 repeats") are read as 0, 10, ..., 90 degrees.
SWEEP_ANGLES_DEG = tuple(float(a) for a in range(0, 91, 10))


@dataclass(frozen=True)
class Quantity:
    name: str
    unit: str
    sweep: bool          # True: a property of the angle sweep, not of one condition
    meaning: str
    of: str = ""         # a sweep quantity: the point quantity it reduces ...
    reduce: str = ""     # ... with "argmin" or "argmax" over SWEEP_ANGLES_DEG


QUANTITIES = {q.name: q for q in (
    Quantity("force_N", "N", False, "largest resultant force through the abscission layer before it separates"),
    Quantity("time_s", "s", False, "fracture time: first load to full separation of the layer"),
    Quantity("failure_displacement_mm", "mm", False,
             "displacement of the stalk end relative to the branch at the peak force (the lab's failure displacement)"),
    Quantity("max_stress_MPa", "MPa", False,
             "peak stress as the paper reports it (its force over an area it does not state): not independent of force_N"),
    Quantity("peak_torque_Nmm", "N*mm", False, "largest resultant moment through the layer"),
    Quantity("damage_time_s", "s", False,
             "time to damage in the layer as the paper words it (Section 2.5); not the fracture time"),
    Quantity("force_argmin_angle_deg", "deg", True, "angle of the smallest force_N over the angle sweep",
             "force_N", "argmin"),
    Quantity("force_argmax_angle_deg", "deg", True, "angle of the largest force_N over the angle sweep",
             "force_N", "argmax"),
    Quantity("time_argmin_angle_deg", "deg", True, "angle of the shortest time_s over the angle sweep",
             "time_s", "argmin"),
)}


def sweep_extremum(angles_deg, values, reduce: str) -> float | None:
    """The angle of the least ("argmin") or largest ("argmax") value over a sweep, refined by the
    vertex of the parabola through the grid extremum and its neighbours (so that it moves
    continuously with the model's parameters instead of jumping between grid angles). None when
    any value along the sweep is missing."""
    import numpy as np

    if any(v is None for v in values):
        return None
    a = np.asarray(angles_deg, float)
    y = np.asarray(values, float) * (1.0 if reduce == "argmin" else -1.0)
    i = int(np.argmin(y))
    if i == 0 or i == len(y) - 1:
        return float(a[i])
    y0, y1, y2 = y[i - 1], y[i], y[i + 1]
    h = a[i + 1] - a[i]
    curvature = y0 - 2 * y1 + y2
    if curvature <= 0 or a[i] - a[i - 1] != h:
        return float(a[i])
    return float(a[i] + 0.5 * h * (y0 - y2) / curvature)


def sweep_runner_up(angles_deg, values, reduce: str) -> dict | None:
    """The sweep's second-best local extremum: {"angle_deg", "gap_rel"}, gap_rel = how much worse its
    value is than the best one's, relative to the best (0.01: 1%). A grid point is a local minimum
    ("argmin"; maximum for "argmax") when no neighbour is lower (higher). None when the curve has one
    local extremum or a value is missing. A small gap means the extremum's angle is ill-conditioned:
    a small change of the model can move it to the other one."""
    import numpy as np

    if any(v is None for v in values):
        return None
    y = np.asarray(values, float) * (1.0 if reduce == "argmin" else -1.0)
    best = int(np.argmin(y))
    local = [k for k in range(len(y)) if k != best and (k == 0 or y[k] <= y[k - 1])
             and (k == len(y) - 1 or y[k] <= y[k + 1])]
    if not local:
        return None
    k = min(local, key=lambda i: y[i])
    return {"angle_deg": float(angles_deg[k]), "gap_rel": float((y[k] - y[best]) / abs(y[best]))}
