"""Viscous stabilisation: the solver's fallback through a structural instability (not physics).

Some runs lose stability under the prescribed motion (the layer's snap-back at twist speeds
where its damage viscosity no longer regularises it; a thin branch's torsion mode at 0 deg with
twist on the default mesh): the tangent's smallest eigenvalue crosses zero, no static
equilibrium lies close to the last one, and Newton's method fails at every step size.
Commercial codes pass such a point by adding artificial viscous forces to every free node
(Abaqus' automatic stabilisation, ANSYS' STABILIZE): each step is then a pseudo-dynamic problem
with a unique solution, the unstable mode runs off at a finite rate, and the static path
resumes once it has settled. solver.model switches the dampers on at the
first failure at the smallest step and off again once the mode has settled, and books what they
dissipate as the ledger's ``stabilisation`` entry (as they weaken it tends to the energy the
instability releases). solver.model.simulate accepts the result only if the neighbouring
fidelity meets the same instability (else it is the mesh's, not the structure's), dampers ten
times weaker give the same force and time (else it is the dampers'), and the energy balance
holds; otherwise the run fails with that reason.

The dampers act on each free node's translation, f = c dx/dt (N, c in N s/mm), and on its
rotation, m = c r^2 phi/dt (N mm; the spatial rotation vector phi of the step, r the length
that scales moments to forces in the solver's residual), with dx and phi measured from the
last accepted configuration (the group's history), which backward Euler makes the step's mean
velocity times dt. The tangent is c/dt per DOF (the rotation's is exact to first order in phi).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import exact, kernels
from .elements import ElementGroup


class StabiliserOutput(NamedTuple):
    """Trial output: each damped node's increment from the last accepted configuration,
    translations (mm) and spatial rotation vectors (rad), (n, 6), and the dampers' forces (N)
    and moments (N mm) on it; the positions and rotations reached (the history an accepted step
    commits)."""

    increment: np.ndarray
    force: np.ndarray
    x: np.ndarray
    r: np.ndarray
    work_Nmm: float      # what the dampers dissipate if the step is accepted (force . increment)


class ViscousStabiliser(ElementGroup):
    """Dampers from every node in ``nodes`` to the ground: ``c_N_s_mm`` on translations and
    ``c_N_s_mm * length_mm**2`` on rotations (see the module docstring)."""

    name = "stabilisation"

    def __init__(self, nodes, c_N_s_mm: float, length_mm: float, x, r):
        self.nodes = np.asarray(nodes, dtype=np.int64)
        self.dofs = 6 * self.nodes[:, None] + np.arange(6)
        self.c = np.concatenate([np.full(3, float(c_N_s_mm)), np.full(3, float(c_N_s_mm) * length_mm ** 2)])
        self._length = float(length_mm)
        self._x0 = np.ascontiguousarray(x[self.nodes], dtype=float)   # where the dampers start
        self._r0 = np.ascontiguousarray(r[self.nodes], dtype=float)

    def initial_history(self):
        return {"x": self._x0.copy(), "r": self._r0.copy()}

    def evaluate(self, x, r, history, dt_s, tangent, f, k):
        xs = np.ascontiguousarray(x[self.nodes])
        rs = np.ascontiguousarray(r[self.nodes])
        inc = np.empty((self.nodes.size, 6))
        kernels.increment(history["x"], history["r"], xs, rs, inc)
        rate = self.c / dt_s
        force = rate * inc
        f[self.dofs] += force
        if tangent:
            d = self.dofs.reshape(-1)
            k[d, d] += np.tile(rate, self.nodes.size)
        # the dampers' force is constant over a backward-Euler step, so its work is force . increment
        # (solver.exact: a correctly rounded sum, the same on every machine)
        return StabiliserOutput(inc, force, xs, rs, exact.dot(force.reshape(-1), inc.reshape(-1)))

    def peak_force_N(self, out):
        """The largest damper force of a trial output (N; a moment counts as moment / length)."""
        return float(max(np.abs(out.force[:, :3]).max(initial=0.0),
                         np.abs(out.force[:, 3:]).max(initial=0.0) / self._length))

    def accepted(self, out):
        return {"x": out.x.copy(), "r": out.r.copy()}

    def dissipation(self, out_old, out_new, history_old):
        return {"stabilisation": out_new.work_Nmm}
