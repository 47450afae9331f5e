"""Bilinear mixed-mode cohesive law of the abscission layer, vectorised over points.

Camanho & Davila (2002, NASA/TM-2002-211737): one penalty stiffness K for all modes,
equivalent opening delta = sqrt(<g_n>^2 + g_s^2), quadratic stress initiation, linear
softening to a mixed-mode failure opening from the power law or the Benzeggagh-Kenane
criterion, irreversible damage, no damage from normal compression (contact stays stiff).
Viscous regularisation as in the paper's Eq. (10) (backward Euler of dv' = (d - dv)/eta).

All functions accept complex input (branches on real parts) so that tangents can be taken
by complex-step differentiation. Openings ``g`` are (..., 3) in the layer frame with the
normal last: (slip 1, slip 2, normal opening), in mm; tractions in MPa.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_TINY = 1e-30


@dataclass(frozen=True)
class CohesiveLaw:
    """The abscission layer's traction-separation law: penalty stiffness (N/mm^3) before damage,
    normal and shear strengths (MPa), mode I and II fracture energies (N/mm), the mixed-mode
    criterion ("power" with its exponent, or Benzeggagh-Kenane with eta) and the damage
    viscosity (s; 0 is rate-independent)."""

    penalty_N_mm3: float
    normal_strength_MPa: float
    shear_strength_MPa: float
    mode1_energy_N_mm: float
    mode2_energy_N_mm: float
    mixed_mode_law: str = "power"     # "power" or "bk"
    exponent: float = 2.0             # power-law exponent, or BK eta
    viscosity_s: float = 0.0

    @classmethod
    def from_params(cls, p) -> "CohesiveLaw":
        law = p.mixed_mode_law
        return cls(p.penalty_N_mm3, p.layer_normal_strength_MPa, p.layer_shear_strength_MPa,
                   p.layer_mode1_energy_N_mm, p.layer_mode2_energy_N_mm, law,
                   p.power_law_exponent if law == "power" else p.bk_exponent, p.viscosity_s)

    @property
    def delta0_normal_mm(self):
        return self.normal_strength_MPa / self.penalty_N_mm3

    @property
    def delta0_shear_mm(self):
        return self.shear_strength_MPa / self.penalty_N_mm3


def _pos(x):
    return np.where(np.real(x) > 0, x, 0.0)


def mixity(g):
    """Equivalent opening delta (mm) and the normal and shear shares m_n, m_s (m_n + m_s = 1)."""
    gn = _pos(g[..., 2])
    gs2 = g[..., 0] ** 2 + g[..., 1] ** 2
    d2 = gn * gn + gs2
    ok = np.real(d2) > _TINY
    d2s = np.where(ok, d2, 1.0)
    delta = np.where(ok, np.sqrt(d2s), 0.0)
    m_n = np.where(ok, gn * gn / d2s, 1.0)
    m_s = np.where(ok, gs2 / d2s, 0.0)
    return delta, m_n, m_s


def onset_and_failure(law: CohesiveLaw, m_n, m_s):
    """Mixed-mode damage-onset and failure openings (mm) for the shares m_n, m_s."""
    dn, ds = law.delta0_normal_mm, law.delta0_shear_mm
    d0 = dn * ds / np.sqrt(ds * ds * m_n + dn * dn * m_s)
    k = law.penalty_N_mm3
    if law.mixed_mode_law == "power":
        a = law.exponent
        pn = np.where(np.real(m_n) > 0, (np.where(np.real(m_n) > 0, m_n, 1.0) / law.mode1_energy_N_mm) ** a, 0.0)
        ps = np.where(np.real(m_s) > 0, (np.where(np.real(m_s) > 0, m_s, 1.0) / law.mode2_energy_N_mm) ** a, 0.0)
        gc = (pn + ps) ** (-1.0 / a)
    else:  # Benzeggagh-Kenane
        b = np.where(np.real(m_s) > 0, np.where(np.real(m_s) > 0, m_s, 1.0) ** law.exponent, 0.0)
        gc = law.mode1_energy_N_mm + (law.mode2_energy_N_mm - law.mode1_energy_N_mm) * b
    df = 2.0 * gc / (k * d0)
    return d0, df, gc


def update(law: CohesiveLaw, g, d_old, dv_old, dt_s):
    """Traction (MPa) and updated damage for openings g, from the committed state.

    Returns (t, d, dv, extra): d is the rate-independent damage (irreversible), dv the viscous
    one that scales the traction; extra holds delta, d0, df for the energy bookkeeping.
    """
    delta, m_n, m_s = mixity(g)
    d0, df, _ = onset_and_failure(law, m_n, m_s)
    active = np.real(delta) > np.real(d0)
    dd = np.where(active, delta, 1.0)
    d_trial = np.where(active, df * (dd - d0) / (dd * (df - d0)), 0.0)
    d_trial = np.where(np.real(d_trial) > 1.0, 1.0, d_trial)
    d = np.where(np.real(d_trial) > np.real(d_old), d_trial, d_old)
    if law.viscosity_s > 0:
        r = dt_s / law.viscosity_s
        dv = (dv_old + r * d) / (1.0 + r)
    else:
        dv = d
    k = law.penalty_N_mm3
    s = (1.0 - dv)
    tn = np.where(np.real(g[..., 2]) > 0, s * k * g[..., 2], k * g[..., 2])
    t = np.stack([s * k * g[..., 0], s * k * g[..., 1], tn], -1)
    return t, d, dv, (delta, d0, df)


def free_energy(law: CohesiveLaw, g, dv):
    """Stored energy per area (N/mm): damaged part for opening/slip, undamaged for compression."""
    k = law.penalty_N_mm3
    gn = np.real(g[..., 2])
    gs2 = np.real(g[..., 0]) ** 2 + np.real(g[..., 1]) ** 2
    gp = np.maximum(gn, 0.0)
    gm = np.minimum(gn, 0.0)
    return 0.5 * k * ((1.0 - dv) * (gp * gp + gs2) + gm * gm)


def fracture_potential(law: CohesiveLaw, d, d0, df):
    """F(d) with dF/dd = K delta_eq(d)^2 / 2, the rate-independent release rate at damage d.

    F(1) - F(0) = G_c(mixity), so increments of F are the fracture part of the dissipation.
    """
    k = law.penalty_N_mm3
    return 0.5 * k * d0 * d0 * df * df / ((df - d0) * (df - d * (df - d0)))
