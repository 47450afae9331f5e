"""The abscission layer: a zero-thickness cohesive disk joining the branch to the stalk.

Plane-sections kinematics with exact rigid face motions: a section point at Y (in the layer
frame E_L, normal e3 pointing from the branch into the stalk) sits at

    branch face  X_b = x_J + R_J (o + E_L Y)      (J: branch node, o: offset to the branch surface)
    stalk face   X_s = x_T + R_T E_L Y            (T: stalk's top node)

and its opening, in the branch face's frame Lambda = R_J E_L, is g = Lambda^T (X_s - X_b):
relative translation plus relative rotation times position, without small-rotation error.
The traction comes from the cohesive law at each point; the element is integrated over the
section quadrature (solver.section).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import cohesive
from .rotations import skew


@dataclass(frozen=True)
class Layer:
    node_branch: int
    node_stalk: int
    frame: np.ndarray       # E_L (3, 3)
    offset_mm: np.ndarray   # o (3,) in the branch node's reference axes
    y_mm: np.ndarray        # (np, 3) section points, third coordinate 0
    w_mm2: np.ndarray       # (np,)
    law: cohesive.CohesiveLaw


def openings(layer: Layer, xj, rj, xt, rt):
    """Openings g (..., np, 3), the face frame Lambda and the lever vectors for the forces."""
    lam = rj @ layer.frame
    b = np.einsum("...ij,pj->...pi", rt @ layer.frame, layer.y_mm)
    c = np.einsum("...ij,pj->...pi", rj, layer.offset_mm + layer.y_mm @ layer.frame.T)
    a = xt[..., None, :] + b - xj[..., None, :] - c
    g = np.einsum("...ji,...pj->...pi", lam, a)
    return g, lam, a, b, c


def internal_force(layer: Layer, xj, rj, xt, rt, d_old, dv_old, dt_s):
    """Forces (..., 12) on (u_J, w_J, u_T, w_T), tractions and the updated damage."""
    g, lam, a, b, c = openings(layer, xj, rj, xt, rt)
    t, d, dv, extra = cohesive.update(layer.law, g, d_old, dv_old, dt_s)
    tau = np.einsum("...ij,...pj->...pi", lam, t) * layer.w_mm2[:, None]
    f_u = tau.sum(-2)
    f_wt = np.cross(b, tau).sum(-2)
    f_wj = -np.cross(a + c, tau).sum(-2)
    f = np.concatenate([-f_u, f_wj, f_u, f_wt], -1)
    return f, g, t, d, dv, extra


def resultant(layer: Layer, t):
    """Resultant force (N) and moment about the disk centre (N mm) in the layer frame."""
    t = np.real(t)
    force = (t * layer.w_mm2[:, None]).sum(-2)
    y = layer.y_mm
    # y x t written out (np.cross's axis handling costs more than the product on 48 points)
    cross = np.stack([y[..., 1] * t[..., 2] - y[..., 2] * t[..., 1], y[..., 2] * t[..., 0] - y[..., 0] * t[..., 2],
                      y[..., 0] * t[..., 1] - y[..., 1] * t[..., 0]], -1)
    moment = (cross * layer.w_mm2[:, None]).sum(-2)
    return force, moment
