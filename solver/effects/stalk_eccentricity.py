"""Eccentricity of the stalk's end from the twist axis (the stalk's growth angle).

The base model puts the stalk's lower end S on the fruit's axis, so the gripper's twist (about
the end-effector axis through the fruit's centre) only twists the stalk. A stalk that grows out
of the fruit off its axis has its end at a distance e from the twist axis: twisting the fruit by
phi then carries S round a circle of radius e, a tangential travel 2 e sin(phi/2) that bends and
shears the stalk -- a twist-only motion pulls. Here the fruit's centre moves sideways by e,
horizontally in the plane of the pull (azimuth_deg), so S sits e off the axis through it.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from . import mechanism

# before the other effects: the grip's effects (grip_slip, grip_compliance) place their nodes at the
# fruit's centre, which this one moves
APPLY_ORDER = -1

EFFECT = mechanism(
    "stalk_eccentricity",
    "the stalk's end off the fruit's (twist) axis: the twist carries the stalk's end round a circle "
    "and pulls it sideways, so twist-only motions give force",
    "stalk_eccentricity_mm", 0.0, 10.0, 0.0, "mm",
    "the stalk's end sits in the fruit's stalk cavity, whose radius is of the order of 10 mm "
    "on a 72-80 mm fruit (Table 1 diameters), and a three-jaw chuck centres the fruit, not "
    "the stalk; a stalk growth angle alpha off the fruit's axis at the cavity's depth adds "
    "d sin(alpha)",
)


def offset_direction(p) -> np.ndarray:
    """Unit vector of the fruit centre's sideways shift: horizontal, in the plane of the pull."""
    ph = math.radians(p.azimuth_deg)
    return np.array([math.cos(ph), math.sin(ph), 0.0])


def apply(sysm, p, case=None):
    centre = np.asarray(sysm.fruit_centre_mm, float) + p.stalk_eccentricity_mm * offset_direction(p)
    sysm = dataclasses.replace(sysm, fruit_centre_mm=centre)
    if sysm.link is None:
        return sysm
    from ..elements import BeamElements
    from ._system import frame_along, replace_element

    s, c = sysm.node_s, sysm.node_c
    x0 = sysm.x0.copy()
    x0[c] = centre
    link = dataclasses.replace(sysm.link, frame=frame_along(centre - x0[s])[None].copy(),
                               length_mm=np.array([float(np.linalg.norm(centre - x0[s]))]))
    sysm = replace_element(sysm, "link", BeamElements("link", link))
    return dataclasses.replace(sysm, x0=x0, link=link)
