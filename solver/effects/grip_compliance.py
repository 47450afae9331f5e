"""Compliance of the grip and the fruit's flesh in series with the stalk (the chuck's cushioning).

The base model joins the gripper to the stalk's end through a rigid fruit. Here the fruit's
centre C (driven by the gripper) and the stalk's end S are joined by a spring, compliant along
the fruit's axis S-C (``grip_axial_compliance_mm_N``) and in twist about it
(``grip_torsional_compliance_rad_Nmm``) and rigid otherwise: the flesh around the stalk's end and
the jaws' cushions deform under the pull and the twist. Quasi-statically the spring adds F c to
the gripper's travel at a force F, and M c_t to its turn at a torque M, and leaves the peak alone
(rate-independent parts).

Tilt-free (default): the fruit's rigid link S-C gets the series compliance. Tilt held: a new
node G at the fruit's centre is driven (``System.drive_node``) and joined to S by the spring.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from . import EffectSpec, ParameterSpec

# The base model's rigid fruit: ~1e4 times the stalk's stiffness (structure.build's link).
_RIGID = 1e4

EFFECT = EffectSpec(
    "grip_compliance",
    "a compliant grip and fruit flesh in series with the stalk (the chuck's cushioning, the flesh "
    "around the stalk's end): more travel and turn to the same force and torque, same peaks",
    (ParameterSpec("grip_axial_compliance_mm_N", 0.0, 0.5, 0.0, "mm/N",
                   "the stalk's end as a rigid punch of radius a = 1.35 mm on the flesh (half-space, "
                   "k = 2aE/(1-nu^2)): apple flesh E = 1.5-6 MPa gives 0.05-0.23 mm/N; the chuck's cushions "
                   "add to it; 0.5 mm/N is twice the softest flesh",
                   declared=True),
     ParameterSpec("grip_torsional_compliance_rad_Nmm", 0.0, 0.2, 0.0, "rad/(N mm)",
                   "the same punch in torsion (k_t = 16 G a^3 / 3, G = E/2.6): 0.04-0.16 rad/(N mm) for "
                   "E = 1.5-6 MPa; 0.2 bounds it with some cushion",
                   declared=True)),
)


def _series(stiff_times_length, length, compliance):
    """c * L with the spring's compliance ``compliance`` added in series (c: EA or GJ)."""
    return length / (length / stiff_times_length + compliance)


def apply(sysm, p, case=None):
    from ..elements import BeamElements
    from ._system import replace_element, spring_beam

    ca, ct = p.grip_axial_compliance_mm_N, p.grip_torsional_compliance_rad_Nmm
    if sysm.link is not None:
        link = sysm.link
        length = float(link.length_mm[0])
        cg, ck = link.c_gamma.copy(), link.c_kappa.copy()
        cg[2] = _series(cg[2], length, ca)
        ck[2] = _series(ck[2], length, ct)
        link = dataclasses.replace(link, c_gamma=cg, c_kappa=ck)
        sysm = replace_element(sysm, "link", BeamElements("link", link))
        return dataclasses.replace(sysm, link=link)
    # tilt held: a driven node G at the fruit's centre, joined to S by the spring
    s, g = sysm.node_s, sysm.n_nodes
    centre = np.asarray(sysm.fruit_centre_mm, float)
    length = float(np.linalg.norm(centre - sysm.x0[s]))
    a_s, j_s, es = sysm.section_area_mm2, sysm.section_polar_mm4, p.stalk_elastic_modulus_MPa
    rigid_t, rigid_r = _RIGID * es * a_s, _RIGID * es * j_s
    cg = np.array([rigid_t, rigid_t, _series(rigid_t, length, ca)])
    ck = np.array([rigid_r, rigid_r, _series(rigid_r, length, ct)])
    spring = BeamElements("grip", spring_beam(s, g, sysm.x0[s], centre, cg, ck))
    sysm = sysm.with_elements(spring, x0=np.concatenate([sysm.x0, centre[None]]))
    return dataclasses.replace(sysm, drive_node=g)
