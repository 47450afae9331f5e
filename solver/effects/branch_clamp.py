"""A branch that turns at its clamps: rotational springs where the 2 x 30 mm branch is held.

The base model clamps the branch rigidly 30 mm either side of the joint. A real branch goes on
beyond (or sits in a rig's clamp that gives): each end may turn against a rotational spring of
compliance ``branch_clamp_compliance_rad_Nmm`` (bending both ways and torsion), its translation
still held. Built as a short stiff beam (0.05 mm, shear- and axially rigid) from each clamp node
to a new fixed node, whose bending and torsional stiffness is 1/compliance.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from . import mechanism

SPRING_LENGTH_MM = 0.05   # short, so the clamp node's translation follows its rotation by < 0.03 * theta mm
_RIGID = 1e4

EFFECT = mechanism(
    "branch_clamp",
    "a branch held less than rigidly at its 30 mm clamps (it continues beyond them, or the clamp gives): "
    "the branch bends more under the joint, so more travel to the same force",
    "branch_clamp_compliance_rad_Nmm", 0.0, 0.1, 0.0, "rad/(N mm)",
    "the branch continuing a length L' beyond the clamp and held there: 1/k between "
    "L'/(4 EI) and L'/EI with EI = 58.94 MPa * pi 3.1^4/4 = 4.27e3 N mm2 (Table 2, Section 2.2.1): "
    "L' = 30-400 mm gives 2e-3 to 0.09; 0.1 bounds it",
)


def apply(sysm, p, case=None):
    from ..elements import BeamElements

    from ._system import spring_beam

    br = sysm.branch
    k_t = _RIGID * br.c_gamma[2] / float(br.length_mm[0])          # rigid translation (N/mm)
    ell = SPRING_LENGTH_MM
    c_gamma = np.full(3, k_t * ell)
    c_kappa = np.full(3, ell / p.branch_clamp_compliance_rad_Nmm)
    x0, groups, fixed = sysm.x0, [], []
    for i, clamp in enumerate(sysm.fixed_nodes):
        outward = np.sign(x0[clamp][0]) or 1.0
        ground = x0[clamp] + np.array([outward * ell, 0.0, 0.0])
        node = len(x0)
        x0 = np.concatenate([x0, ground[None]])
        groups.append(BeamElements(f"branch_clamp_{i}", spring_beam(clamp, node, x0[clamp], ground, c_gamma, c_kappa)))
        fixed.append(node)
    sysm = sysm.with_elements(*groups, x0=x0)
    return dataclasses.replace(sysm, fixed_nodes=tuple(fixed))
