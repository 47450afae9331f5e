"""Synthetic measurements made with a predictor: for checking that the loop finds what was planted.

Each condition is its own group; every quantity is measured once with multiplicative Gaussian
noise of ``relative_noise`` (the rows carry no sd, so the loop weights them relatively).
"""
from __future__ import annotations

import numpy as np

from .measurements import Condition, Measurement, MeasurementSet


def design_conditions() -> list:
    """Acceptance 1's conditions: the 36 design points of the bao2024 study plus pure pulls at 0
    and 90 deg (5 mm/s), as (angle_deg, pull_mm_s, twist_rad_s) tuples."""
    from ..designs import preset_design

    table = preset_design("bao2024").table[["angle_deg", "pull_mm_s", "twist_rad_s"]]
    return [tuple(map(float, r)) for r in table.itertuples(index=False)] + [(0.0, 5.0, 0.0), (90.0, 5.0, 0.0)]


def synthetic_measurements(predictor, conditions, params: dict, quantities=("force_N", "time_s"),
                           relative_noise: float = 0.05, seed: int = 0) -> MeasurementSet:
    """``conditions``: (angle_deg, pull_mm_s, twist_rad_s) tuples; ``params``: the planted model."""
    rng = np.random.default_rng(seed)
    answers = predictor.predict([(dict(params), tuple(map(float, c))) for c in conditions])
    rows = []
    for i, (c, answer) in enumerate(zip(conditions, answers)):
        for q in quantities:
            value = answer.get(q)
            if value is None:
                continue
            noisy = float(value) * (1.0 + relative_noise * rng.standard_normal())
            rows.append(Measurement(len(rows) + 2, Condition(*map(float, c)), q, noisy, None, None,
                                    "synthetic", f"c{i:02d}"))
    return MeasurementSet("<synthetic>", tuple(rows))
