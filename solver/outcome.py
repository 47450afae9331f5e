"""Outcome of a pick: has the stalk broken? (solver/README.md, "Outcome of a pick").

Criterion (stress, Table 2): the stalk breaks when, in one of its elements, every fibre of the
section carries the failure stress, ``|sigma| >= (1 - REL_TOL) * failure_MPa``. Table 2's
failure stress is a tensile test's peak load over the specimen's section, i.e. the mean stress
across the section when it can carry no more; in the fibre model, whose stress is capped at
that value (perfectly plastic beyond), a section whose every fibre is at the cap has exhausted
its resistance to the current combination of axial force and bending: it cannot take any more
load, and any further travel of the fruit only stretches it. In a pure pull this is exactly the
tensile test's failure. Compressed fibres count at the same stress (Table 2 gives no
compressive strength). Table 2 gives no failure strain, so no strain criterion is used.
"""
from __future__ import annotations

import numpy as np

# A capped fibre's stress equals the failure stress to round-off; this only absorbs that.
REL_TOL = 1e-9


def stalk_section_failed(sigma_MPa, failure_MPa: float) -> bool:
    """True when some element's fibres (a row of ``sigma_MPa``, (n_el, n_fibres)) are all at the
    failure stress. ``sigma_MPa`` None (an elastic stalk) never fails."""
    if sigma_MPa is None or not np.isfinite(failure_MPa):
        return False
    at_cap = np.abs(np.asarray(sigma_MPa)) >= (1.0 - REL_TOL) * failure_MPa
    return bool(np.any(np.all(at_cap, axis=1)))
