"""The branch-stalk-fruit system: nodes, element groups, and assembly.

Layout (mm): the branch runs along x through the origin, clamped at x = +-L_b. The layer
sits one offset below the branch axis at its middle node J; the stalk hangs from the layer
(node T) down the -z axis to its lower end S, which is fixed in the rigid fruit; the fruit's
centre C is half the fruit's axial diameter below S.

The system is a list of element groups (solver.elements: beams, the cohesive layer, and any
a physics effect adds, solver.effects); ``assemble`` loops over them and each adds its
internal forces and, when asked, its tangent (analytic, equal to the complex-step derivative to
round-off) into the global arrays. ``_element_inputs`` and ``_full_tangent`` are the numpy reference
forms of the complex-step perturbation, kept for the verification tests.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from . import beam, cohesive, elements, layer as layer_mod
from .rotations import skew
from .section import disk_quadrature

H_CS = 1e-30   # complex-step size

# Fidelity levels: elements per branch half, stalk elements, section mesh refinement and
# quadrature order, and step limits per step: fruit travel, fruit rotation, damage increment, and
# how far any node may move or turn beyond the fruit's rigid motion (the spring-back after separation).
FIDELITY = {
    "coarse": dict(n_branch=2, n_stalk=4, refine=0, intorder=4, du_mm=0.40, dphi_rad=0.080, dd=0.20, travel_mm=2.0, turn_rad=0.4),
    "default": dict(n_branch=4, n_stalk=8, refine=1, intorder=2, du_mm=0.20, dphi_rad=0.040, dd=0.10, travel_mm=0.5, turn_rad=0.1),
    "fine": dict(n_branch=8, n_stalk=16, refine=1, intorder=4, du_mm=0.10, dphi_rad=0.020, dd=0.05, travel_mm=0.25, turn_rad=0.05),
}

# reference frames: columns are the element axes e1, e2, e3 (e3 along the element)
FRAME_BRANCH = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
FRAME_STALK = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


def _perturbations():
    """(7, 12) complex-step directions: row 0 unperturbed, rows 1-6 perturb the second node's
    translation and rotation. The first node's columns follow from objectivity (below)."""
    d = np.zeros((7, 12))
    d[1:, 6:] = np.eye(6)
    return d


def _full_tangent(k2, f, x1, x2):
    """Element tangent (n, 12, 12) from its second-node columns k2 (n, 12, 6).

    Rigid translation: the first node's translation columns are minus the second's. Rigid
    rotation theta (dx_a = theta x x_a, dw_a = theta) turns every force block f_i into
    theta x f_i, so K_w1 = -[f]x - K_w2 - K_u2 ([x1]x - [x2]x).
    """
    ku2, kw2 = k2[..., :3], k2[..., 3:]
    fh = skew(f.reshape(f.shape[0], 4, 3)).reshape(f.shape[0], 12, 3)
    kw1 = -fh - kw2 - ku2 @ (skew(x1) - skew(x2))
    return np.concatenate([-ku2, kw1, ku2, kw2], -1)


_PERT = _perturbations()


@dataclass
class System:
    """The discretised system: reference positions, the element groups and the supports.

    ``elements`` is what ``assemble`` loops over (one name each); ``branch``, ``stalk``,
    ``link`` and ``layer`` are the model's own groups' data, named for the bookkeeping.
    """

    x0: np.ndarray                 # (n_nodes, 3) reference positions
    branch: beam.BeamGroup
    stalk: beam.BeamGroup
    layer: layer_mod.Layer
    fixed_nodes: tuple
    node_s: int
    fruit_centre_mm: np.ndarray
    section_area_mm2: float
    section_polar_mm4: float
    fid: dict = field(default_factory=dict)
    link: beam.BeamGroup | None = None   # rigid fruit between S and its centre node (tilt-free mode)
    node_c: int | None = None
    elements: tuple = ()                 # element groups (solver.elements.ElementGroup), assembled in order
    drive_node: int | None = None        # the node the gripper drives, if an effect puts one between
                                         # the gripper and the fruit (None: C when tilt-free, else S)
    settle: bool = False                 # solve the equilibrium under the effects' loads with the fruit
                                         # free before the gripper holds it (e.g. the fruit's weight)

    @property
    def groups(self):
        """The beam groups' data (branch, stalk and, tilt-free, the fruit link)."""
        return (self.branch, self.stalk) + ((self.link,) if self.link is not None else ())

    @property
    def n_nodes(self):
        return len(self.x0)

    @property
    def ndof(self):
        return 6 * self.n_nodes

    def element(self, name: str):
        """The element group called ``name``."""
        for grp in self.elements:
            if grp.name == name:
                return grp
        raise KeyError(name)

    def with_elements(self, *groups, x0=None) -> "System":
        """A copy with more element groups (and, optionally, more nodes): what an effect returns."""
        return dataclasses.replace(self, elements=self.elements + tuple(groups),
                                   x0=self.x0 if x0 is None else x0)


def build(p, fidelity: str, effects=None, case=None) -> System:
    """The system for parameters ``p`` at ``fidelity``, with the physics effects applied
    (``effects``: callables ``(System, params, case) -> System``; None means every registered
    one, solver.effects; ``case``: the LoadCase the system is built for, or None)."""
    fid = FIDELITY[fidelity]
    nb, ns = fid["n_branch"], fid["n_stalk"]
    lb, ls = p.branch_half_length_mm, p.stalk_length_mm
    xb = np.stack([np.linspace(-lb, lb, 2 * nb + 1), np.zeros(2 * nb + 1), np.zeros(2 * nb + 1)], 1)
    z0 = -p.joint_offset_mm
    xs = np.stack([np.zeros(ns + 1), np.zeros(ns + 1), z0 - np.linspace(0.0, ls, ns + 1)], 1)
    x0 = np.concatenate([xb, xs])
    j, t = nb, 2 * nb + 1
    s = t + ns

    rb = 0.5 * p.branch_diameter_mm
    a_b, i_b = np.pi * rb ** 2, np.pi * rb ** 4 / 4
    eb, gb, kap = p.branch_elastic_modulus_MPa, p.branch_shear_modulus_MPa, p.shear_correction
    branch = beam.BeamGroup(
        nodes=np.stack([np.arange(2 * nb), np.arange(1, 2 * nb + 1)], 1),
        frame=np.broadcast_to(FRAME_BRANCH, (2 * nb, 3, 3)).copy(),
        length_mm=np.full(2 * nb, lb / nb),
        c_gamma=np.array([kap * gb * a_b, kap * gb * a_b, eb * a_b]),
        c_kappa=np.array([eb * i_b, eb * i_b, gb * 2 * i_b]))

    rs = 0.5 * p.stalk_diameter_mm
    sec = disk_quadrature(rs, fid["refine"], fid["intorder"])
    a_s = sec.area_mm2
    j_s = float((sec.w_mm2 * (sec.y_mm ** 2).sum(1)).sum())
    es, gs = p.stalk_elastic_modulus_MPa, p.stalk_shear_modulus_MPa
    stalk = beam.BeamGroup(
        nodes=np.stack([np.arange(t, s), np.arange(t + 1, s + 1)], 1),
        frame=np.broadcast_to(FRAME_STALK, (ns, 3, 3)).copy(),
        length_mm=np.full(ns, ls / ns),
        c_gamma=np.array([kap * gs * a_s, kap * gs * a_s, es * a_s]),
        c_kappa=np.array([es * j_s / 2, es * j_s / 2, gs * j_s]),
        fibre_y_mm=sec.y_mm, fibre_w_mm2=sec.w_mm2, modulus_MPa=es,
        yield_MPa=p.stalk_yield_stress_MPa, hardening_MPa=p.stalk_hardening_modulus_MPa,
        failure_MPa=p.stalk_failure_stress_MPa)

    y3 = np.concatenate([sec.y_mm, np.zeros((sec.n, 1))], 1)
    lay = layer_mod.Layer(node_branch=j, node_stalk=t, frame=FRAME_STALK,
                          offset_mm=np.array([0.0, 0.0, -p.joint_offset_mm]),
                          y_mm=y3, w_mm2=sec.w_mm2, law=cohesive.CohesiveLaw.from_params(p))
    centre = x0[s] + np.array([0.0, 0.0, -0.5 * p.fruit_axial_diameter_mm])
    link = node_c = None
    if p.fruit_tilt_free:
        # the rigid fruit as a beam ~1e4 times stiffer than the stalk, from S to the centre node C
        node_c = s + 1
        x0 = np.concatenate([x0, centre[None]])
        link = beam.BeamGroup(nodes=np.array([[s, node_c]]), frame=FRAME_STALK[None].copy(),
                              length_mm=np.array([0.5 * p.fruit_axial_diameter_mm]),
                              c_gamma=np.full(3, 1e4 * es * a_s), c_kappa=np.full(3, 1e4 * es * j_s))
    groups = [elements.BeamElements("branch", branch), elements.BeamElements("stalk", stalk)]
    if link is not None:
        groups.append(elements.BeamElements("link", link))
    groups.append(elements.LayerElement("layer", lay))
    sysm = System(x0=x0, branch=branch, stalk=stalk, layer=lay, fixed_nodes=(0, 2 * nb), node_s=s,
                  fruit_centre_mm=centre, section_area_mm2=a_s, section_polar_mm4=j_s, fid=fid,
                  link=link, node_c=node_c, elements=tuple(groups))
    if effects is None:
        from .effects import registered
        effects = registered()
    for effect in effects:
        sysm = effect(sysm, p, case)
    return sysm


@dataclass
class State:
    """Configuration (node positions and rotations) and each element group's committed history
    variables (``history[group name]``: name -> array)."""

    x: np.ndarray            # (n_nodes, 3) mm
    r: np.ndarray            # (n_nodes, 3, 3)
    history: dict = field(default_factory=dict)

    def copy(self):
        return State(self.x.copy(), self.r.copy(),
                     {g: {k: a.copy() for k, a in h.items()} for g, h in self.history.items()})


def initial_state(sysm: System) -> State:
    n = sysm.n_nodes
    return State(sysm.x0.copy(), np.broadcast_to(np.eye(3), (n, 3, 3)).copy(),
                 {grp.name: grp.initial_history() for grp in sysm.elements})


def _element_inputs(xa, ra, xb, rb, tangent):
    if not tangent:
        return xa, xb, ra, rb
    d = _PERT * (1j * H_CS)
    eye = np.eye(3)
    x1 = xa[:, None, :] + d[None, :, 0:3]
    r1 = (eye + skew(d[:, 3:6]))[None] @ ra[:, None]
    x2 = xb[:, None, :] + d[None, :, 6:9]
    r2 = (eye + skew(d[:, 9:12]))[None] @ rb[:, None]
    return x1, x2, r1, r2


_NO_TANGENT = np.zeros((0, 0))


def assemble(sysm: System, st: State, com: State, dt_s: float, tangent: bool = True, k_out=None):
    """Internal forces (ndof,), tangent (ndof, ndof) or None, and each group's trial output
    (``out[group name]``, a named tuple) at configuration ``st`` from the history of ``com``.
    ``k_out``: an (ndof, ndof) array to hold the tangent (overwritten), instead of a new one."""
    f = np.zeros(sysm.ndof)
    if not tangent:
        k = _NO_TANGENT
    elif k_out is None:
        k = np.zeros((sysm.ndof, sysm.ndof))
    else:
        k = k_out
        k.fill(0.0)
    x = np.ascontiguousarray(st.x, dtype=float)
    r = np.ascontiguousarray(st.r, dtype=float)
    out = {}
    for grp in sysm.elements:
        out[grp.name] = grp.evaluate(x, r, com.history[grp.name], dt_s, tangent, f, k)
    return f, (k if tangent else None), out
