"""The fruit slipping in the gripper's cushioned jaws about the twist axis (friction-limited twist).

The base model turns the fruit rigidly with the gripper. A three-jaw chuck with cushioning on
its jaws (the paper's Section 3.2 rig) holds the apple by friction: it can pass a torque about
its own (twist) axis only up to T_s = mu N r (friction coefficient of the cushion on the peel,
the jaws' total normal force, the contact radius). Beyond it the fruit slips and the chuck turns
on. At an oblique grip the stalk's end sits R sin(theta) (31 mm at 60 deg) off the twist axis, so
a rigidly held fruit drags it round a circle and the layer fails within ~0.15 rad of twist; a
slipping fruit stops dragging it once the stalk's resistance reaches T_s, and the pull does the
rest. This is what lets a real grip turn ~2 rad before the layer separates.

Mechanism: the gripper drives a new node G at the fruit's centre (``System.drive_node``); the
fruit is a node F at the same place, joined to the stalk's end S by a rigid link (tilt held) or
being what the gripper drove before (tilt free: the fruit's centre C; or the grip_compliance
effect's node). The joint G-F (``SlipJoint``) is rigid in translation and in rotation about the
axes across d (penalties 1e5 times the stalk's stiffness, _RIGID), and
rigid-plastic about d: elastic with the same penalty up to |M| = T_s, then sliding at T_s (a
return mapping on the slip angle, the joint's history). The friction work T_s |d phi_slip| is
the ledger's "friction" entry.
"""
from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np

from . import mechanism

_RIGID = 1e5        # rigid fruit and joint, x the stalk's stiffness (the base link's 1e4 leaves 0.4% in a 60 deg held pull, 1e5 0.05%; 1e6 doubles the steps)
_EXTRA_SLIP_JOINT = 1   # kernels.EXTRA_SLIP_JOINT (not imported here: the solver's modules load in apply)

EFFECT = mechanism(
    "grip_slip",
    "the fruit slips in the gripper's cushioned jaws about the twist axis once the torque about it "
    "reaches the friction torque T_s = mu N r: at an oblique grip the twist stops dragging the "
    "stalk's end round its circle, so the layer takes far more twist (and time) before it fails",
    "grip_slip_torque_Nmm", 20.0, 1000.0, 1000.0, "N mm",
    "T_s = mu N r: cushion on apple peel mu = 0.3-0.9, a bruise-free grip's total normal force "
    "N = 3-30 N, contact radius r = 30-46 mm (half of Table 1's 59.6-92.8 mm diameters): "
    "27-1240 N mm. Off = 1000 N mm: above any torque the stalk can put on the grip before the "
    "layer fails (its pull capacity 24.3 N at lever <= 36.15 mm plus the layer's torsional "
    "capacity ~15 N mm: < 900 N mm), so the grip never slips -- the base model",
)


class SlipOutput(NamedTuple):
    """Trial output of the slip joint: the elastic rotation of F from the slipped grip (rad, in the
    grip's frame), the gap x_F - x_G (mm), the slip angle about d (rad) and the twist moment (N mm)."""

    theta: np.ndarray
    gap: np.ndarray
    slip_rad: float
    moment_Nmm: float


class SlipJoint:
    """Rigid joint between the driven node G and the fruit node F, except a friction-limited
    rotation about the twist axis d (grip frame); an element group (solver.elements) with a
    compiled kernel (a CompiledExtra: kernels.slip_joint, which holds the return mapping and the
    complex-step tangent).

    With A = exp([d phi_slip]x) the committed slip and theta the rotation vector of
    (R_G A)^T R_F, the joint's moment on F is R_G A (k_rot theta_across + M d), where theta_across
    is theta's part across d and M = k_rot asin(theta . d) while |M| <= T_s (elastic), else
    M = T_s sign and the slip angle takes up the rest; the translations are joined by k_trans."""

    extra_kind = _EXTRA_SLIP_JOINT

    def __init__(self, name, node_g, node_f, axis, k_trans_N_mm, k_rot_Nmm, slip_torque_Nmm):
        self.name = name
        self.node_g, self.node_f = int(node_g), int(node_f)
        self.axis = np.asarray(axis, float) / np.linalg.norm(axis)
        self.k_trans, self.k_rot, self.slip_torque = float(k_trans_N_mm), float(k_rot_Nmm), float(slip_torque_Nmm)
        self.dofs = np.concatenate([6 * self.node_g + np.arange(6), 6 * self.node_f + np.arange(6)])[None].astype(np.int64)
        self._par = np.concatenate([self.axis, [self.k_trans, self.k_rot, self.slip_torque, 0.0, 0.0]])

    def initial_history(self):
        return {"slip": np.zeros(1)}

    def extra_row(self, history):
        return self.dofs[0], self._par, float(history["slip"][0])

    def output_of_extra(self, row):
        return SlipOutput(row[0:3].copy(), row[3:6].copy(), float(row[6]), float(row[7]))

    def evaluate(self, x, r, history, dt_s, tangent, f, k):
        from ..elements import evaluate_extra

        return evaluate_extra(self, x, r, history, tangent, f, k)

    def accepted(self, out):
        return {"slip": np.array([out.slip_rad])}

    def stored_energy(self, out):
        d = self.axis
        twist = out.theta @ d
        across = out.theta - twist * d
        return float(0.5 * self.k_rot * across @ across + 0.5 * out.moment_Nmm ** 2 / self.k_rot
                     + 0.5 * self.k_trans * out.gap @ out.gap)

    def dissipation(self, out_old, out_new, history_old):
        return {"friction": abs(out_new.moment_Nmm * (out_new.slip_rad - float(history_old["slip"][0])))}


def _skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _rodrigues(d, phi):
    """exp([d phi]x) for a unit axis d and a real angle phi."""
    k = _skew(d)
    return np.eye(3) + np.sin(phi) * k + (1.0 - np.cos(phi)) * (k @ k)


def twist_axis(p, case) -> np.ndarray:
    """The end effector's (twist) axis d for the load case (the fruit's axis -z without one)."""
    if case is None:
        return np.array([0.0, 0.0, -1.0])
    from ..model import pull_direction

    return pull_direction(case.angle_deg, p.azimuth_deg)


def apply(sysm, p, case=None):
    from ..elements import BeamElements
    from ._system import spring_beam

    centre = np.asarray(sysm.fruit_centre_mm, float)
    a_s, j_s, es = sysm.section_area_mm2, sysm.section_polar_mm4, p.stalk_elastic_modulus_MPa
    x0 = sysm.x0
    groups = []
    if sysm.drive_node is not None:
        node_f = sysm.drive_node                       # e.g. grip_compliance's node at the centre
    elif sysm.node_c is not None:
        node_f = sysm.node_c                           # tilt free: the fruit's centre C
    else:                                              # tilt held: a fruit node F, rigid link F-S
        node_f = len(x0)
        x0 = np.concatenate([x0, centre[None]])
        s = sysm.node_s
        groups.append(BeamElements("fruit", spring_beam(s, node_f, x0[s], centre, np.full(3, _RIGID * es * a_s),
                                                        np.full(3, _RIGID * es * j_s))))
    length = float(np.linalg.norm(centre - x0[sysm.node_s]))
    node_g = len(x0)
    x0 = np.concatenate([x0, x0[node_f][None]])
    joint = SlipJoint("grip_slip", node_g, node_f, twist_axis(p, case), _RIGID * es * a_s / length,
                      _RIGID * es * j_s / length, p.grip_slip_torque_Nmm)
    sysm = sysm.with_elements(*groups, joint, x0=x0)
    return dataclasses.replace(sysm, drive_node=node_g)
