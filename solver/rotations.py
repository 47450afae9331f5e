"""SO(3) helpers on stacked arrays, written to stay complex-analytic.

Every function takes arrays with leading batch dimensions and works for complex input, so
that the element tangents can be taken by complex-step differentiation (perturbation
``i*h`` with h ~ 1e-30 gives derivatives exact to round-off). Branches are chosen on real
parts only; series expansions replace the formulas near zero angle, where the closed forms
lose analyticity.
"""
from __future__ import annotations

import numpy as np

from . import exact

_SMALL = 1e-4  # |angle|^2 below which the series forms are used (error ~ angle^8)


def skew(v):
    """Skew matrix [v]x of vectors v (..., 3) -> (..., 3, 3)."""
    out = np.zeros(v.shape + (3,), dtype=v.dtype)
    out[..., 0, 1] = -v[..., 2]
    out[..., 0, 2] = v[..., 1]
    out[..., 1, 0] = v[..., 2]
    out[..., 1, 2] = -v[..., 0]
    out[..., 2, 0] = -v[..., 1]
    out[..., 2, 1] = v[..., 0]
    return out


def vee(a):
    """Axial vector of the skew part: (a - a^T)/2 -> (..., 3)."""
    out = np.empty(a.shape[:-1], dtype=a.dtype)
    out[..., 0] = a[..., 2, 1] - a[..., 1, 2]
    out[..., 1] = a[..., 0, 2] - a[..., 2, 0]
    out[..., 2] = a[..., 1, 0] - a[..., 0, 1]
    return 0.5 * out


def _rsq(v):
    return np.sum(v * v, axis=-1)


def _safe_sqrt(x2):
    small = np.real(x2) < _SMALL
    return np.sqrt(np.where(small, 1.0, x2)), small


def expm(v):
    """Rotation matrix exp([v]x) (Rodrigues) for rotation vectors v (..., 3)."""
    t2 = _rsq(v)
    t, small = _safe_sqrt(t2)
    a = np.where(small, 1 - t2 / 6 + t2 ** 2 / 120 - t2 ** 3 / 5040, np.sin(t) / t)
    b = np.where(small, 0.5 - t2 / 24 + t2 ** 2 / 720 - t2 ** 3 / 40320, (1 - np.cos(t)) / np.where(small, 1.0, t2))
    k = skew(v)
    eye = np.broadcast_to(np.eye(3), k.shape)
    return eye + a[..., None, None] * k + b[..., None, None] * exact.matmul(k, k)


def quat_from_matrix(q):
    """Unit quaternion (w, x, y, z) of rotation matrices whose angle is below ~170 deg."""
    tr = q[..., 0, 0] + q[..., 1, 1] + q[..., 2, 2]
    w = 0.5 * np.sqrt(1.0 + tr)
    v = vee(q) / (2.0 * w)[..., None]
    return w, v


def matrix_from_quat(w, v):
    """Rotation matrix of a unit quaternion (w, v)."""
    k = skew(v)
    eye = np.broadcast_to(np.eye(3), k.shape)
    return eye + 2.0 * w[..., None, None] * k + 2.0 * exact.matmul(k, k)


def logm(q):
    """Rotation vector of rotation matrices (angle below ~170 deg)."""
    w, v = quat_from_matrix(q)
    s2 = _rsq(v)
    s, small = _safe_sqrt(s2)
    r2 = s2 / (w * w)
    g = np.where(small, (2.0 / w) * (1 - r2 / 3 + r2 ** 2 / 5 - r2 ** 3 / 7), 2.0 * np.arctan(s / w) / s)
    return v * g[..., None]


def half_rotation(q):
    """Rotation matrix of half the rotation of q (same axis, half angle)."""
    w, v = quat_from_matrix(q)
    wp = 1.0 + w
    n = np.sqrt(wp * wp + _rsq(v))
    return matrix_from_quat(wp / n, v / n[..., None])


def jr(phi):
    """Right Jacobian of SO(3): log(exp(phi) exp(d)) ~ phi + jr_inv(phi) d,  exp(phi+d) ~ exp(phi) exp(jr(phi) d)."""
    t2 = _rsq(phi)
    t, small = _safe_sqrt(t2)
    a = np.where(small, 0.5 - t2 / 24 + t2 ** 2 / 720 - t2 ** 3 / 40320, (1 - np.cos(t)) / np.where(small, 1.0, t2))
    b = np.where(small, 1 / 6 - t2 / 120 + t2 ** 2 / 5040 - t2 ** 3 / 362880,
                 (t - np.sin(t)) / np.where(small, 1.0, t2 * t))
    k = skew(phi)
    eye = np.broadcast_to(np.eye(3), k.shape)
    return eye - a[..., None, None] * k + b[..., None, None] * exact.matmul(k, k)


def jr_inv(phi):
    """Inverse of the right Jacobian of SO(3)."""
    t2 = _rsq(phi)
    t, small = _safe_sqrt(t2)
    c = np.where(small, 1 / 12 + t2 / 720 + t2 ** 2 / 30240 + t2 ** 3 / 1209600,
                 1 / np.where(small, 1.0, t2) - (1 + np.cos(t)) / (2 * t * np.sin(t)))
    k = skew(phi)
    eye = np.broadcast_to(np.eye(3), k.shape)
    return eye + 0.5 * k + c[..., None, None] * exact.matmul(k, k)
