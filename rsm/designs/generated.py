"""What a design type may return besides a plain array of coded runs."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, eq=False)
class Generated:
    """Coded runs with optional block indices (one per run, from 0; written as 1, 2, ...) or block
    labels written verbatim (an augmented design's: the existing runs' labels, then the new block's),
    runs kept verbatim from an existing design (the first ``len(fixed_actual)`` rows, in actual
    units, never moved) and facts to report."""

    coded: np.ndarray
    blocks: np.ndarray | None = None
    fixed_actual: np.ndarray | None = None
    fixed_labels: tuple = ()
    block_labels: tuple = ()
    info: dict = field(default_factory=dict)
    centres_included: bool = False  # the type placed the centre points itself (per block)
