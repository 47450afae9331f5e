"""Synthetic measurements made with a predictor: for checking that the loop finds what was planted.

Each condition is its own group; every quantity is measured once with multiplicative Gaussian
noise of ``relative_noise`` (the rows carry no sd, so the loop weights them relatively), or, with
``resolution``, that noise plus an instrument's absolute noise floor, and the rows carry the sd
sqrt((relative_noise * measured)^2 + resolution^2).

Why a floor: a pure twist about the stalk's own axis pulls with no force; the solver's answer is
round-off (~1e-12 N) that changes completely with any parameter. Measured relatively, "5% of
nothing" would weight that row by 1e12 and the round-off would decide the fit; a load cell reads
such a force as zero within its resolution, and so should synthetic data.
"""
from __future__ import annotations

import numpy as np

from .measurements import Condition, Measurement, MeasurementSet

# An instrument's absolute noise floor (sd), in each quantity's unit: a load cell of the 50 N class
# resolves ~0.01 N (0.02% of its range); a force trace sampled at 1 kHz times a fracture to 1 ms.
RESOLUTION = {"force_N": 0.01, "time_s": 0.001}


def design_conditions() -> list:
    """Acceptance 1's conditions: the 36 design points of the bao2024 study plus pure pulls at 0
    and 90 deg (5 mm/s), as (angle_deg, pull_mm_s, twist_rad_s) tuples."""
    from ..designs import preset_design

    table = preset_design("bao2024").table[["angle_deg", "pull_mm_s", "twist_rad_s"]]
    return [tuple(map(float, r)) for r in table.itertuples(index=False)] + [(0.0, 5.0, 0.0), (90.0, 5.0, 0.0)]


def synthetic_measurements(predictor, conditions, params: dict, quantities=("force_N", "time_s"),
                           relative_noise: float = 0.05, seed: int = 0,
                           resolution: dict | None = None) -> MeasurementSet:
    """``conditions``: (angle_deg, pull_mm_s, twist_rad_s) tuples; ``params``: the planted model;
    ``resolution``: quantity -> absolute noise sd (e.g. ``RESOLUTION``), None for relative noise only.
    The relative noise draws are the same with and without a floor (the floor's come from a
    second stream of the same seed)."""
    rng = np.random.default_rng(seed)
    floor_rng = np.random.default_rng([seed, 1])
    answers = predictor.predict([(dict(params), tuple(map(float, c))) for c in conditions])
    rows = []
    for i, (c, answer) in enumerate(zip(conditions, answers)):
        for q in quantities:
            value = answer.get(q)
            if value is None:
                continue
            noisy = float(value) * (1.0 + relative_noise * rng.standard_normal())
            sd = None
            if resolution is not None:
                floor = float(resolution[q])
                noisy += floor * floor_rng.standard_normal()
                sd = float(np.hypot(relative_noise * noisy, floor))
            rows.append(Measurement(len(rows) + 2, Condition(*map(float, c)), q, noisy, sd, None,
                                    "synthetic", f"c{i:02d}"))
    return MeasurementSet("<synthetic>", tuple(rows))
