"""The noise model of a measurement set: each row's standard error and how it was obtained.

- ``sd``: the row gives its sd, so its standard error is ``sd / sqrt(n)``.
- ``relative``: the row gives none, so its standard error is ``relative_noise * |value| / sqrt(n)``,
  with ``relative_noise`` given by the caller or, when not given, estimated from the data's
  replicates: rows with the same condition, setup and quantity and no ``n`` (single
  measurements), pooled as the relative sd about their mean.

Weighted residuals are ``(predicted - measured) / standard_error``; with a right noise model
their sum of squares is chi-square distributed, which the selection rule uses.
"""
from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass

import numpy as np

from ..errors import RsmInputError
from .measurements import SMALLEST_STANDARD_ERROR, MeasurementSet
from .quantities import QUANTITIES


@dataclass(frozen=True)
class NoiseModel:
    sigma: np.ndarray              # standard error of each row, in the row's unit
    weighting: tuple[str, ...]     # "sd" or "relative", per row
    relative_noise: float | None   # the relative sd used for the "relative" rows
    relative_noise_source: str     # "given", "replicates (k dof)" or "unused"


def replicate_relative_sd(data: MeasurementSet) -> tuple[float | None, int]:
    """Pooled relative sd of single-measurement replicates, and its degrees of freedom."""
    sets = defaultdict(list)
    for r in data.rows:
        if r.sd is None and (r.n or 1) == 1 and r.value != 0:
            sets[(r.condition, r.quantity)].append(r.value)
    ss, dof = 0.0, 0
    for values in sets.values():
        if len(values) >= 2:
            mean = float(np.mean(values))
            ss += float(np.sum(((np.asarray(values) - mean) / mean) ** 2))
            dof += len(values) - 1
    return (math.sqrt(ss / dof), dof) if dof else (None, 0)


def noise_model(data: MeasurementSet, relative_noise: float | None = None) -> NoiseModel:
    if relative_noise is not None and not (math.isfinite(relative_noise) and 0 < relative_noise <= 1):
        raise RsmInputError(f"relative noise {relative_noise!r} must be a fraction in (0, 1] (0.05 for 5%)")
    needs_relative = any(r.sd is None for r in data.rows)
    source = "unused"
    if needs_relative:
        if relative_noise is not None:
            source = "given"
        else:
            relative_noise, dof = replicate_relative_sd(data)
            if relative_noise is None:
                raise RsmInputError("some rows have no sd and the data have no replicates to estimate the "
                                    "noise from: give the relative noise (e.g. 0.05)")
            source = f"replicates ({dof} dof)"
    sigma, weighting = [], []
    for r in data.rows:
        if r.sd is not None:
            sigma.append(r.standard_error)
            weighting.append("sd")
        else:
            if r.value == 0:
                raise RsmInputError(f"measurements {data.path} line {r.line}: a value of 0 without sd cannot be "
                                    "weighted relatively; give its sd")
            sigma.append(relative_noise * abs(r.value) / math.sqrt(r.n or 1))
            weighting.append("relative")
        if not sigma[-1] >= SMALLEST_STANDARD_ERROR:
            unit = QUANTITIES[r.quantity].unit
            origin = "its sd and n" if weighting[-1] == "sd" else "its value and the relative noise"
            raise RsmInputError(f"measurements {data.path} line {r.line}: the standard error {sigma[-1]:.3g} {unit} "
                                f"(from {origin}) is below {SMALLEST_STANDARD_ERROR:g} {unit}; a unit slip?")
    return NoiseModel(np.asarray(sigma), tuple(weighting), relative_noise if needs_relative else None, source)
