"""A layer whose area differs from the stalk's section: the cohesive disk's radius scaled.

The base model gives the abscission layer the stalk's section (2.7 mm diameter, 5.73 mm2). The
layer sits at the stalk's base, which flares into the branch, and the stalk's diameter itself
varies (2.7 +- 0.3 mm, Section 2.2.1). ``layer_area_ratio`` = A_layer / A_stalk scales the
disk's radius by its square root (section points y -> sqrt(ratio) y, weights w -> ratio w), so
the layer's force capacity in pure pull scales with it (sigma_n A) and its torsional capacity
with ratio^1.5. The stalk's own section is unchanged.
"""
from __future__ import annotations

import dataclasses
import math

from . import mechanism

EFFECT = mechanism(
    "layer_area",
    "an abscission layer larger or smaller than the stalk's section (the stalk flares at its base; "
    "its diameter varies): the layer's strength in force scales with its area",
    "layer_area_ratio", 0.6, 1.3, 1.0, "",
    "low: a stalk of 2.1 mm, two standard deviations below Section 2.2.1's 2.7 +- 0.3 mm "
    "((2.1/2.7)^2 = 0.6); high: the ratio at which the layer's pull capacity reaches the "
    "stalk's failure load (5.56/4.283 = 1.30, Tables 2-3) -- above it the stalk would yield "
    "without end before the layer separates, which no pull test shows. (Table 3's 22.4 and "
    "25.5 mm2 are the tested branch samples' cross-sections, not layer areas.)",
)


def apply(sysm, p, case=None):
    from ..elements import LayerElement
    from ._system import replace_element

    ratio = p.layer_area_ratio
    lay = dataclasses.replace(sysm.layer, y_mm=sysm.layer.y_mm * math.sqrt(ratio), w_mm2=sysm.layer.w_mm2 * ratio)
    sysm = replace_element(sysm, "layer", LayerElement("layer", lay))
    return dataclasses.replace(sysm, layer=lay)
