"""The stalk's end rocking in the fruit's flesh: a rotational spring where the stalk meets the fruit.

The base model builds the stalk into a rigid fruit: its lower end S turns only as the fruit turns.
But the stalk ends in soft flesh (Table 4: E = 5 MPa, against the stalk's 141 MPa), which lets
its end tilt under the stalk's bending moment. For a rigid circular punch of the stalk's radius a
on an elastic half-space the rocking stiffness is K_r = 8 G a^3 / (3 (1 - nu)) (the rocking of a
rigid circular footing; Richart, Hall & Woods 1970, Vibrations of Soils and Foundations,
Table 10-2): with a = 1.35 mm, nu = 0.35 and G = E / 2.7, 18.7 N mm/rad at E = 5 MPa, about the
stalk's own bending stiffness E I / L = 19 N mm/rad. So where the grip holds the fruit's attitude
(the chuck, fruit_tilt_free = 0) the flesh can take up much of the stalk's S-bend; where the
fruit swings free (a wire rope) the moment at S is small and the spring does little.

Mechanism: the stalk's last element ends a short length l (ROCK_LENGTH_FRACTION of it) above S at
a new node E, and a spring beam E-S of length l joins them: rigid in translation and in twist
(``_RIGID`` times the stalk element's stiffness), compliant in bending, with rotational
stiffness 1 / c about both axes across the stalk (c = ``stalk_base_rocking_compliance_rad_Nmm``;
in series with the rigid value, so that c -> 0 tends to the base model).
Everything on the fruit's side (the link, the drive, the other effects' springs) stays at S. The
spring's energy enters the ledger's "elastic".
"""
from __future__ import annotations

import dataclasses

import numpy as np

from . import mechanism

_RIGID = 1e4                  # the spring's translation and twist, x the stalk element's (as the base link)
ROCK_LENGTH_FRACTION = 0.01   # the spring's length, of the stalk's last element: its lateral give
                              # F l^2 c / 3 is then ~1e-5 of the stalk's bending deflection

EFFECT = mechanism(
    "stalk_base_rocking",
    "the stalk's end rocks in the soft flesh it grows from: a rotational spring between the stalk "
    "and the fruit, which relieves the stalk's bending where the grip holds the fruit's attitude",
    "stalk_base_rocking_compliance_rad_Nmm", 0.0, 0.2, 0.0, "rad/(N mm)",
    "a rigid punch of the stalk's radius (1.35 mm) rocking on a half-space of apple flesh, "
    "K_r = 8 G a^3 / (3 (1 - nu)), nu = 0.35: E = 1.5-6 MPa (Table 4: 5 MPa) gives "
    "0.045-0.18 rad/(N mm) (0.053 at 5 MPa); 0.2 bounds the softest flesh; 0 = the stalk built "
    "into a rigid fruit (the base model)",
)


def apply(sysm, p, case=None):
    compliance = p.stalk_base_rocking_compliance_rad_Nmm
    if compliance == 0.0:
        return sysm
    from ..elements import BeamElements
    from ._system import replace_element, spring_beam

    stalk, s = sysm.stalk, sysm.node_s
    last = int(np.flatnonzero(stalk.nodes[:, 1] == s)[0])      # the stalk's element ending at S
    above = int(stalk.nodes[last, 0])
    element_mm = float(stalk.length_mm[last])
    spring_mm = ROCK_LENGTH_FRACTION * element_mm
    up = (sysm.x0[above] - sysm.x0[s]) / np.linalg.norm(sysm.x0[above] - sysm.x0[s])
    node_e = sysm.n_nodes
    x_e = sysm.x0[s] + spring_mm * up
    nodes, length = stalk.nodes.copy(), stalk.length_mm.copy()
    nodes[last, 1], length[last] = node_e, element_mm - spring_mm
    stalk = dataclasses.replace(stalk, nodes=nodes, length_mm=length)
    # rigid in translation and twist: _RIGID times what one stalk element has over its length
    scale = _RIGID * spring_mm / element_mm
    c_gamma = scale * np.asarray(stalk.c_gamma, float)
    # c_kappa / l = 1 / compliance, in series with the rigid value: a compliance near 0 then tends
    # to the built-in end instead of an ill-conditioned stiffness (the calibration's fits probe it)
    rigid_bending = scale * float(stalk.c_kappa[0])
    bending = spring_mm / (spring_mm / rigid_bending + compliance)
    c_kappa = np.array([bending, bending, scale * float(stalk.c_kappa[2])])
    spring = BeamElements("stalk_base", spring_beam(node_e, s, x_e, sysm.x0[s], c_gamma, c_kappa,
                                                    frame=stalk.frame[last]))
    sysm = replace_element(sysm, "stalk", BeamElements("stalk", stalk))
    sysm = sysm.with_elements(spring, x0=np.concatenate([sysm.x0, x_e[None]]))
    return dataclasses.replace(sysm, stalk=stalk)
