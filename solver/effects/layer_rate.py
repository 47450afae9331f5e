"""Rate dependence of the layer's strength: sigma = sigma_ref (1 + c log10(rate / rate_ref)).

Table 3's layer strengths were measured at 5 mm/min (Section 2.3: "the velocity was 5 mm/min"),
while the picking motions run at 1-10 mm/s and 0.5-3 rad/s, 12 to 120 times faster. Plant
tissues, like wood, are stronger when loaded faster. The rate is the nominal speed of the
stalk's face at the layer, ``pull_mm_s + twist_rad_s * stalk radius`` (mm/s); both the normal and
the tangential strength scale by the factor (clamped below at 0.1), the fracture energies stay
Table 3's. Needs the load case (``structure.build(..., case=...)``, as ``simulate`` does).
"""
from __future__ import annotations

import dataclasses
import math

from . import mechanism

# The speed at which Table 3's strengths were measured: 5 mm/min (paper, Section 2.3).
REFERENCE_RATE_MM_S = 5.0 / 60.0
MIN_FACTOR = 0.1

EFFECT = mechanism(
    "layer_rate",
    "a layer stronger when loaded faster: Table 3's strengths hold at the tensile test's 5 mm/min, "
    "the picking motions run 1-2 decades faster",
    "layer_rate_sensitivity", 0.0, 0.15, 0.0, "1/decade",
    "strength gain per tenfold rate; wood and green plant tissue gain of the order of "
    "5-10% per decade of loading rate (e.g. Wood Handbook FPL-GTR-190, ch. 5, rate of loading); "
    "0.15 is a wide upper bound; 0 = rate-independent (the base model)",
)


def strength_factor(p, case) -> float:
    """The strength multiplier (1) at the load case's rate."""
    rate = case.pull_mm_s + case.twist_rad_s * 0.5 * p.stalk_diameter_mm
    return max(MIN_FACTOR, 1.0 + p.layer_rate_sensitivity * math.log10(rate / REFERENCE_RATE_MM_S))


def apply(sysm, p, case=None):
    if case is not None and case.pull_mm_s == 0 and case.twist_rad_s == 0:
        return sysm
    if case is None:
        from ..interface import SolverInputError
        raise SolverInputError("layer_rate_sensitivity needs the load case: build(p, fidelity, case=...)")
    from ..elements import LayerElement
    from ._system import replace_element

    k = strength_factor(p, case)
    law = sysm.layer.law
    law = dataclasses.replace(law, normal_strength_MPa=law.normal_strength_MPa * k,
                              shear_strength_MPa=law.shear_strength_MPa * k)
    lay = dataclasses.replace(sysm.layer, law=law)
    sysm = replace_element(sysm, "layer", LayerElement("layer", lay))
    return dataclasses.replace(sysm, layer=lay)
