"""The fruit's weight preloading the stalk before the gripper takes hold.

The base model starts from an unloaded stalk. A hanging fruit of mass m pulls its stalk down
with m g before the picking motion starts: here a dead load m g acts on the fruit -- on its
centre C (tilt free) or on the stalk's end S (tilt held: the fruit is not a node then) -- and the
solver first finds where the fruit hangs free under it (``System.settle``); the gripper then takes
hold there and drives from it. Gravity is along the fruit's axis (-z): the model's stalk hangs
vertically under the branch, so the weight is along a 0 deg pull (the pull angle theta is
measured from that axis), it adds to a 0 deg pull and is at theta to an oblique one.

The load's potential, -W . u, is part of the stored energy; the ledger counts energies from the
settled state, so the balance covers the picking motion. Limitation: with the tilt held and an
eccentric stalk, the weight's moment about S is not applied (the chuck holds the tilt anyway).
"""
from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np

from . import mechanism

G_M_S2 = 9.81     # standard gravity; kg * m/s^2 = N

EFFECT = mechanism(
    "fruit_weight",
    "the fruit's weight hanging on the stalk: the layer carries m g before the motion starts, so the "
    "pull adds less to reach the strength (at 0 deg the weight is along the pull)",
    "fruit_mass_kg", 0.0, 0.40, 0.0, "kg",
    "Table 1 (100 Red Fuji apples): 175.2-389.1 g, mean 287.6 g; 0.40 kg bounds the heaviest; "
    "0 = no weight (the base model, which ignores gravity)",
)


class WeightOutput(NamedTuple):
    u: np.ndarray    # (3,) mm, displacement of the loaded node


def _load_group(node, x0, weight_N):
    from ..elements import CompiledExtra
    from ..kernels import EXTRA_DEAD_LOAD

    class DeadLoad(CompiledExtra):
        """A constant force (N) on a node's translation; its potential -W.u is stored energy
        (compiled: kernels.extra)."""

        extra_kind = EXTRA_DEAD_LOAD

        def __init__(self):
            self.name, self.node, self.x0 = "fruit_weight", node, np.array(x0, float)
            self.load = np.array([0.0, 0.0, -weight_N])
            self.dofs = np.array([6 * node + np.arange(3)])
            self._dofs = np.concatenate([self.dofs[0], np.zeros(9, np.int64)])
            self.load_factor = 1.0               # the settling ramps it (model._settle)

        def extra_row(self, history):
            return self._dofs, np.concatenate([self.load, self.x0, [self.load_factor, 0.0]]), 0.0

        def output_of_extra(self, row):
            return WeightOutput(row[0:3].copy())

        def stored_energy(self, out):
            return -self.load_factor * float(self.load @ out.u)

    return DeadLoad()


def apply(sysm, p, case=None):
    node = sysm.node_c if sysm.node_c is not None else sysm.node_s
    group = _load_group(node, sysm.x0[node], p.fruit_mass_kg * G_M_S2)
    return dataclasses.replace(sysm.with_elements(group), settle=True)
