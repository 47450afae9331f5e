"""Helpers the effect modules share: replacing a group of the built system, and spring beams."""
from __future__ import annotations

import dataclasses

import numpy as np


def replace_element(sysm, name: str, group):
    """``sysm`` with its element group ``name`` replaced by ``group`` (same place in the order)."""
    return dataclasses.replace(sysm, elements=tuple(group if g.name == name else g for g in sysm.elements))


def frame_along(direction) -> np.ndarray:
    """A right-handed frame (columns e1, e2, e3) with e3 along ``direction``."""
    e3 = np.asarray(direction, float) / np.linalg.norm(direction)
    trial = np.array([1.0, 0.0, 0.0]) if abs(e3[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = trial - (trial @ e3) * e3
    e1 /= np.linalg.norm(e1)
    return np.column_stack([e1, np.cross(e3, e1), e3])


def spring_beam(node_a: int, node_b: int, xa, xb, c_gamma, c_kappa, frame=None):
    """One elastic co-rotational beam from node a to node b: a spring whose translational
    stiffnesses are c_gamma / L (N/mm; shear, shear, axial) and rotational ones c_kappa / L
    (N mm/rad; bending, bending, torsion about a-b). Exact under large rotations, and its
    energy enters the ledger's "elastic" like any beam's."""
    from ..beam import BeamGroup

    xa, xb = np.asarray(xa, float), np.asarray(xb, float)
    frame = frame_along(xb - xa) if frame is None else np.asarray(frame, float)
    return BeamGroup(nodes=np.array([[node_a, node_b]]), frame=frame[None].copy(),
                     length_mm=np.array([float(np.linalg.norm(xb - xa))]),
                     c_gamma=np.asarray(c_gamma, float), c_kappa=np.asarray(c_kappa, float))
