"""Geometrically exact (co-rotational) 3D beam elements, vectorised over elements.

Two-node elements with one integration point (Simo-Reissner strains, Crisfield & Jelenic's
objective interpolation): with nodal triads Lambda_a = R_a E (E the element's reference
frame, e3 along the axis), the relative rotation Q = Lambda_1^T Lambda_2 and the mid triad
Lambda_m = Lambda_1 Q^(1/2),

    curvature/twist   K     = log(Q) / L0
    shear/extension   Gamma = Lambda_m^T (x2 - x1) / L0 - e3

Both are invariant under rigid motions, so large rotations are exact and a rigid rotation
produces no force. The strain variation B (below) is written out; the element tangent is its
complex-step derivative (exact to round-off), taken by the caller. Nodal rotation increments
are spatial spins w: R <- exp([w]x) R.

Sections: ``elastic`` (resultants C * strain) or ``fibre`` (axial fibre stresses at the
section quadrature points, elastic-plastic with linear hardening capped at the failure
stress; shear and torsion elastic).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import exact
from .rotations import half_rotation, jr, jr_inv, logm, skew


@dataclass(frozen=True)
class BeamGroup:
    """Elements sharing a section: connectivity (n_el, 2), reference frames (n_el, 3, 3), lengths."""

    nodes: np.ndarray
    frame: np.ndarray
    length_mm: np.ndarray
    c_gamma: np.ndarray          # (3,) kGA, kGA, EA  [N]   (EA unused for fibre sections)
    c_kappa: np.ndarray          # (3,) EI1, EI2, GJ  [N mm2] (EI unused for fibre sections)
    fibre_y_mm: np.ndarray | None = None   # (nf, 2)
    fibre_w_mm2: np.ndarray | None = None  # (nf,)
    modulus_MPa: float = 0.0
    yield_MPa: float = np.inf
    hardening_MPa: float = 0.0
    failure_MPa: float = np.inf

    @property
    def plastic(self) -> bool:
        return self.fibre_y_mm is not None

    @property
    def n(self) -> int:
        return len(self.length_mm)


def strains(x1, x2, r1, r2, frame, length):
    """Gamma (..., 3), K (..., 3) and the intermediate quantities for ``bmatrix``."""
    l1 = r1 @ frame
    l2 = r2 @ frame
    q = np.swapaxes(l1, -1, -2) @ l2
    phi = logm(q)
    lm = l1 @ half_rotation(q)
    v = np.einsum("...ji,...j->...i", lm, x2 - x1)
    e3 = np.array([0.0, 0.0, 1.0])
    gamma = v / length[..., None] - e3
    kappa = phi / length[..., None]
    return gamma, kappa, (l2, lm, v, phi)


def bmatrix(aux, length):
    """Strain variations d(Gamma, K) / d(u1, w1, u2, w2): (..., 6, 12)."""
    l2, lm, v, phi = aux
    l2t = np.swapaxes(l2, -1, -2)
    lmt = np.swapaxes(lm, -1, -2)
    vh = skew(v)
    jinv = jr_inv(phi)
    a = 0.5 * vh @ jr(0.5 * phi) @ jinv @ l2t
    ki = jinv @ l2t
    z = np.zeros_like(lmt)
    row_g = np.concatenate([-lmt, vh @ lmt - a, lmt, a], -1)
    row_k = np.concatenate([z, -ki, z, ki], -1)
    return np.concatenate([row_g, row_k], -2) / length[..., None, None]


def fibre_stress(group: BeamGroup, eps, ep_old, alpha_old):
    """1D return mapping with linear hardening up to the failure stress, then perfectly plastic."""
    e, h = group.modulus_MPa, group.hardening_MPa
    sy, su = group.yield_MPa, group.failure_MPa
    s_tr = e * (eps - ep_old)
    sgn = np.where(np.real(s_tr) >= 0, 1.0, -1.0)
    a_tr = s_tr * sgn
    sy_old = np.minimum(sy + h * alpha_old, su)
    f_tr = a_tr - sy_old
    plastic = np.real(f_tr) > 0
    dg_h = f_tr / (e + h)
    capped = np.real(sy + h * (alpha_old + dg_h)) > su
    dg = np.where(capped, (a_tr - su) / e, dg_h)
    dg = np.where(plastic, dg, 0.0)
    sigma = s_tr - e * dg * sgn
    return sigma, ep_old + dg * sgn, alpha_old + dg


def resultants(group: BeamGroup, gamma, kappa, state):
    """Stress resultants (..., 6) = (shear1, shear2, axial, moment1, moment2, torque) and new state."""
    if not group.plastic:
        s = np.concatenate([gamma * group.c_gamma, kappa * group.c_kappa], -1)
        return s, None
    ep_old, alpha_old = state            # (n_el, nf)
    y = group.fibre_y_mm
    w = group.fibre_w_mm2
    eps = gamma[..., 2:3] + kappa[..., 0:1] * y[:, 1] - kappa[..., 1:2] * y[:, 0]
    extra = eps.ndim - ep_old.ndim
    shape = ep_old.shape[:1] + (1,) * extra + ep_old.shape[1:]
    sigma, ep, alpha = fibre_stress(group, eps, ep_old.reshape(shape), alpha_old.reshape(shape))
    n = sigma @ w
    m1 = (sigma * y[:, 1]) @ w
    m2 = -(sigma * y[:, 0]) @ w
    s = np.stack([group.c_gamma[0] * gamma[..., 0], group.c_gamma[1] * gamma[..., 1], n,
                  m1, m2, group.c_kappa[2] * kappa[..., 2]], -1)
    return s, (sigma, ep, alpha)


def internal_force(group: BeamGroup, x1, x2, r1, r2, state):
    """Element internal forces (..., 12) in (u1, w1, u2, w2) order, resultants and fibre output."""
    extra = x1.ndim - 2
    frame = group.frame.reshape(group.frame.shape[:1] + (1,) * extra + (3, 3))
    length = group.length_mm.reshape(group.length_mm.shape[:1] + (1,) * extra)
    gamma, kappa, aux = strains(x1, x2, r1, r2, frame, length)
    s, fib = resultants(group, gamma, kappa, state)
    b = bmatrix(aux, length)
    f = length[..., None] * np.einsum("...ij,...i->...j", b, s)
    return f, s, (gamma, kappa), fib


def internal_forces(groups, frame, length, x1, x2, r1, r2, states):
    """``internal_force`` for several groups at once (kinematics batched over all their elements).

    ``frame``/``length`` are the groups' arrays concatenated in order; returns f and per-group
    (strains, fibre output).
    """
    extra = x1.ndim - 2
    frame = frame.reshape(frame.shape[:1] + (1,) * extra + (3, 3))
    length = length.reshape(length.shape[:1] + (1,) * extra)
    gamma, kappa, aux = strains(x1, x2, r1, r2, frame, length)
    parts, outs, start = [], [], 0
    for grp, state in zip(groups, states):
        sl = slice(start, start + grp.n)
        s, fib = resultants(grp, gamma[sl], kappa[sl], state)
        parts.append(s)
        outs.append(((gamma[sl], kappa[sl]), fib))
        start += grp.n
    s = np.concatenate(parts, 0)
    b = bmatrix(aux, length)
    f = length[..., None] * np.einsum("...ij,...i->...j", b, s)
    return f, outs


def strain_energy(group: BeamGroup, gamma, kappa, fib):
    """Elastic energy stored in each element (N mm)."""
    gamma, kappa = np.real(gamma), np.real(kappa)
    if not group.plastic:
        dens = 0.5 * (exact.matvec(gamma ** 2, group.c_gamma) + exact.matvec(kappa ** 2, group.c_kappa))
    else:
        sigma = np.real(fib[0])
        dens = (0.5 * exact.matvec(sigma ** 2 / group.modulus_MPa, group.fibre_w_mm2)
                + 0.5 * (group.c_gamma[0] * gamma[..., 0] ** 2 + group.c_gamma[1] * gamma[..., 1] ** 2
                         + group.c_kappa[2] * kappa[..., 2] ** 2))
    return group.length_mm * dens
