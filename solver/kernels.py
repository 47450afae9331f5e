"""Compiled (numba) element kernels: the same mathematics as beam.py, cohesive.py, layer.py and
rotations.py, written per element and per section point instead of vectorised over stacked
small arrays, so that a run costs microseconds per element instead of the interpreter's
overhead on tiny arrays (issue 12: ~1.9 ms per assembly before, tens of microseconds now).

The numpy modules stay the readable reference; tests/test_solver_kernels.py checks these
kernels against them (forces, strains, tractions, tangents) to round-off.

Tangents are analytic (the second node's twelve columns, _beam_k2 and _layer_k2; the first
node's from translation and rotation invariance, as structure._full_tangent): the derivative of
the forces along the very directions the complex step of the numpy forms perturbs, so they equal
that tangent to round-off (tested), including plasticity (the fibre section's consistent tangent)
and damage. Complex arithmetic remains only where a scalar function is differentiated by a
complex step: the coefficients of J_r^-1 and J_r (one scalar each) and the cohesive law at a
point whose damage is growing (three steps). The arithmetic helpers below are generic, so the
same code compiles for both.

Compile cache: ``cache=True`` writes to NUMBA_CACHE_DIR, which this module points at the
user's cache directory ($XDG_CACHE_HOME or ~/.cache, then rsm-apple/numba) unless the user has
set it, so that nothing is written into the source tree. Only the solver's physics imports this
module; ``rsm --help`` and ``rsm fit`` never do.
"""
from __future__ import annotations

import os


def _cache_dir() -> str:
    """The user's cache directory for the compiled kernels; a temporary one when it cannot be
    created (a read-only home), so that a run never fails for want of a cache."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    path = os.path.join(base, "rsm-apple", "numba")
    try:
        os.makedirs(path, exist_ok=True)
        if os.access(path, os.W_OK):
            return path
    except OSError:
        pass
    import tempfile
    shared = os.path.join(tempfile.gettempdir(), f"rsm-apple-numba-{os.getuid() if hasattr(os, 'getuid') else 'user'}")
    # numba loads pickled index files from its cache: in a shared temporary folder, reuse only a
    # folder this user owns and no one else can write, else compile into a private new one
    return shared if _private_folder(shared) else tempfile.mkdtemp(prefix="rsm-apple-numba-")


def _private_folder(path: str) -> bool:
    """True when ``path`` is (or is now made) a real folder of this user's, writable by no one else."""
    import stat
    try:
        os.mkdir(path, 0o700)
    except FileExistsError:
        pass
    except OSError:
        return False
    try:
        st = os.lstat(path)
    except OSError:
        return False
    mine = not hasattr(os, "getuid") or st.st_uid == os.getuid()
    return stat.S_ISDIR(st.st_mode) and mine and not st.st_mode & (stat.S_IWGRP | stat.S_IWOTH)


if "NUMBA_CACHE_DIR" not in os.environ:
    os.environ["NUMBA_CACHE_DIR"] = _cache_dir()

import math  # noqa: E402

import numpy as np  # noqa: E402
from numba import njit, types  # noqa: E402
from numba.extending import overload  # noqa: E402

H_CS = 1e-30      # complex-step size (as structure.H_CS)
_SMALL = 1e-4     # |angle|^2 below which the series forms are used (as rotations._SMALL)
_TINY = 1e-30     # as cohesive._TINY

jit = njit(cache=True, nogil=True, error_model="numpy")
_OVERLOAD_OPTIONS = {"error_model": "numpy", "nogil": True}


# --------------------------------------------------------------------------- complex-step arithmetic
# The imaginary parts carry derivatives times H_CS = 1e-30, so every second-order term is ~1e-60
# relative, far below double precision: an analytic function is its first-order expansion,
# f(a + ib) = f(a) + i b f'(a), exactly as the complex step itself. These forms give the same
# numbers as the complex library functions to round-off, without their costly general branches.

# The helpers below are generic (numba.extending.overload): on complex numbers the first-order
# forms, on real numbers the plain real operation, which is the complex form's real part. So the
# same beam and rotation code compiles for the unperturbed evaluation in real arithmetic (the
# same real parts, to the bit, at a fraction of the cost) and for the perturbed ones in complex.

def _is_complex(*tys):
    return any(isinstance(t, types.Complex) for t in tys)


def _div(x, y):
    """x / y"""
    raise NotImplementedError("compiled code only")


@overload(_div, jit_options=_OVERLOAD_OPTIONS)
def _div_impl(x, y):
    if _is_complex(x, y):
        def impl(x, y):
            yr = y.real
            return complex(x.real / yr, (x.imag * yr - x.real * y.imag) / (yr * yr))
        return impl
    return lambda x, y: x / y


def _divr(x, e):
    """x / e for a real e (componentwise: the real part is the real division)"""
    raise NotImplementedError("compiled code only")


@overload(_divr, jit_options=_OVERLOAD_OPTIONS)
def _divr_impl(x, e):
    if _is_complex(x):
        return lambda x, e: complex(x.real / e, x.imag / e)
    return lambda x, e: x / e


def _generic(doc, on_complex, on_real):
    """A one-argument scalar function z -> f(z) for compiled code: ``on_complex`` (the first-order
    form) when z is complex, ``on_real`` (the plain real operation) otherwise. Both take ``z``."""
    def f(z):
        raise NotImplementedError("compiled code only")

    def typer(z):
        return on_complex if _is_complex(z) else on_real

    f.__doc__ = doc
    overload(f, jit_options=_OVERLOAD_OPTIONS)(typer)
    return f


# sqrt(a + ib) = sqrt(a) + ib / (2 sqrt(a)); atan' = 1 / (1 + a^2); cos' = -sin; sin' = cos
_sqrt = _generic("sqrt z", lambda z: complex(math.sqrt(z.real), z.imag / (2.0 * math.sqrt(z.real))),
                 lambda z: math.sqrt(z))
_atan = _generic("atan z", lambda z: complex(math.atan(z.real), z.imag / (1.0 + z.real * z.real)),
                 lambda z: math.atan(z))
_cos = _generic("cos z", lambda z: complex(math.cos(z.real), -z.imag * math.sin(z.real)), lambda z: math.cos(z))
_sin = _generic("sin z", lambda z: complex(math.sin(z.real), z.imag * math.cos(z.real)), lambda z: math.sin(z))
_zero_like = _generic("0 of z's number type", lambda z: 0.0 + 0.0j, lambda z: 0.0)


def _real_like(re, z):
    """the real number re in z's number type"""
    raise NotImplementedError("compiled code only")


@overload(_real_like, jit_options=_OVERLOAD_OPTIONS)
def _real_like_impl(re, z):
    if _is_complex(z):
        return lambda re, z: complex(re, 0.0)
    return lambda re, z: re


def _pow(z, p):
    """z ** p for z with a positive real part"""
    raise NotImplementedError("compiled code only")


@overload(_pow, jit_options=_OVERLOAD_OPTIONS)
def _pow_impl(z, p):
    if _is_complex(z):
        def impl(z, p):
            a = z.real
            v = a ** p
            return complex(v, z.imag * p * v / a)
        return impl
    return lambda z, p: z ** p


# --------------------------------------------------------------------------- small 3x3 algebra

@jit
def _skew(v, out):
    out[0, 0] = 0.0
    out[0, 1] = -v[2]
    out[0, 2] = v[1]
    out[1, 0] = v[2]
    out[1, 1] = 0.0
    out[1, 2] = -v[0]
    out[2, 0] = -v[1]
    out[2, 1] = v[0]
    out[2, 2] = 0.0


@jit
def _mm(a, b, out):
    for i in range(3):
        for j in range(3):
            s = a[i, 0] * b[0, j]
            s += a[i, 1] * b[1, j]
            s += a[i, 2] * b[2, j]
            out[i, j] = s


@jit
def _dot3(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


# 3x3 matrices below are 9-tuples in row-major order (registers, not arrays)

@jit
def _m9(m):
    """The 3x3 array m as a 9-tuple."""
    return (m[0, 0], m[0, 1], m[0, 2], m[1, 0], m[1, 1], m[1, 2], m[2, 0], m[2, 1], m[2, 2])


@jit
def _skew9(v):
    return (0.0, -v[2], v[1], v[2], 0.0, -v[0], -v[1], v[0], 0.0)


@jit
def _mm9(a, b):
    """a b"""
    return (a[0] * b[0] + a[1] * b[3] + a[2] * b[6], a[0] * b[1] + a[1] * b[4] + a[2] * b[7],
            a[0] * b[2] + a[1] * b[5] + a[2] * b[8],
            a[3] * b[0] + a[4] * b[3] + a[5] * b[6], a[3] * b[1] + a[4] * b[4] + a[5] * b[7],
            a[3] * b[2] + a[4] * b[5] + a[5] * b[8],
            a[6] * b[0] + a[7] * b[3] + a[8] * b[6], a[6] * b[1] + a[7] * b[4] + a[8] * b[7],
            a[6] * b[2] + a[7] * b[5] + a[8] * b[8])


@jit
def _t9(a):
    """a^T"""
    return (a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8])


@jit
def _mtm9(a, b):
    """a^T b"""
    return _mm9(_t9(a), b)


@jit
def _mbt9(a, b):
    """a b^T"""
    return _mm9(a, _t9(b))


@jit
def _eye_plus(m):
    """I + m"""
    return (m[0] + 1.0, m[1], m[2], m[3], m[4] + 1.0, m[5], m[6], m[7], m[8] + 1.0)


@jit
def _quat(q):
    """Unit quaternion (w, v) of a rotation matrix (9-tuple; angle below ~170 deg)."""
    tr = q[0] + q[4] + q[8]
    w = 0.5 * _sqrt(1.0 + tr)
    w2 = 2.0 * w
    return w, (_div(0.5 * (q[7] - q[5]), w2), _div(0.5 * (q[2] - q[6]), w2), _div(0.5 * (q[3] - q[1]), w2))


@jit
def _logq(w, v):
    """log of the unit quaternion (w, v): the rotation vector."""
    s2 = _dot3(v, v)
    if s2.real < _SMALL:
        r2 = _div(s2, w * w)
        g = _div(2.0, w) * (1 - _divr(r2, 3.0) + _divr(r2 * r2, 5.0) - _divr(r2 * r2 * r2, 7.0))
    else:
        s = _sqrt(s2)
        g = _div(2.0 * _atan(_div(s, w)), s)
    return (v[0] * g, v[1] * g, v[2] * g)


@jit
def _half_rotation_q(w, v):
    """The half rotation of the unit quaternion (w, v), a 9-tuple."""
    wp = 1.0 + w
    n = _sqrt(wp * wp + _dot3(v, v))
    wn = _div(wp, n)
    k = _skew9((_div(v[0], n), _div(v[1], n), _div(v[2], n)))
    kk = _mm9(k, k)
    return _eye_plus((2.0 * wn * k[0] + 2.0 * kk[0], 2.0 * wn * k[1] + 2.0 * kk[1], 2.0 * wn * k[2] + 2.0 * kk[2],
                      2.0 * wn * k[3] + 2.0 * kk[3], 2.0 * wn * k[4] + 2.0 * kk[4], 2.0 * wn * k[5] + 2.0 * kk[5],
                      2.0 * wn * k[6] + 2.0 * kk[6], 2.0 * wn * k[7] + 2.0 * kk[7], 2.0 * wn * k[8] + 2.0 * kk[8]))


@jit
def _jr_half_ab(t2):
    """The coefficients (a, b) of J_r(psi) = I - a [psi]x + b [psi]x^2 at t2 = |psi|^2."""
    if t2.real < _SMALL:
        a = 0.5 - _divr(t2, 24.0) + _divr(t2 * t2, 720.0) - _divr(t2 * t2 * t2, 40320.0)
        b = 1 / 6 - _divr(t2, 120.0) + _divr(t2 * t2, 5040.0) - _divr(t2 * t2 * t2, 362880.0)
    else:
        t = _sqrt(t2)
        a = _div(1 - _cos(t), t2)
        b = _div(t - _sin(t), t2 * t)
    return a, b


@jit
def _jr_inv_c(t2):
    """The coefficient c of J_r^-1(phi) = I + [phi]x / 2 + c [phi]x^2 at t2 = |phi|^2."""
    if t2.real < _SMALL:
        return 1 / 12 + _divr(t2, 720.0) + _divr(t2 * t2, 30240.0) + _divr(t2 * t2 * t2, 1209600.0)
    t = _sqrt(t2)
    return _div(1.0, t2) - _div(1 + _cos(t), 2 * t * _sin(t))


@jit
def _jr_pair(phi):
    """J_r^-1(phi) and J_r(phi / 2) (rotations.jr): halving is exact in binary, so |phi/2|^2 =
    |phi|^2 / 4, [phi/2]x = [phi]x / 2 and its square [phi]x^2 / 4 are the very numbers a direct
    evaluation at phi / 2 would compute."""
    t2 = _dot3(phi, phi)
    c = _jr_inv_c(t2)
    k = _skew9(phi)
    kk = _mm9(k, k)
    jinv = _eye_plus((0.5 * k[0] + c * kk[0], 0.5 * k[1] + c * kk[1], 0.5 * k[2] + c * kk[2],
                      0.5 * k[3] + c * kk[3], 0.5 * k[4] + c * kk[4], 0.5 * k[5] + c * kk[5],
                      0.5 * k[6] + c * kk[6], 0.5 * k[7] + c * kk[7], 0.5 * k[8] + c * kk[8]))
    a, b = _jr_half_ab(0.25 * _dot3(phi, phi))
    jh = _eye_plus((-a * (0.5 * k[0]) + b * (0.25 * kk[0]), -a * (0.5 * k[1]) + b * (0.25 * kk[1]),
                    -a * (0.5 * k[2]) + b * (0.25 * kk[2]), -a * (0.5 * k[3]) + b * (0.25 * kk[3]),
                    -a * (0.5 * k[4]) + b * (0.25 * kk[4]), -a * (0.5 * k[5]) + b * (0.25 * kk[5]),
                    -a * (0.5 * k[6]) + b * (0.25 * kk[6]), -a * (0.5 * k[7]) + b * (0.25 * kk[7]),
                    -a * (0.5 * k[8]) + b * (0.25 * kk[8])))
    return jinv, jh


# --------------------------------------------------------------------------- real rotations (state updates)

@jit
def expm_real(v, out):
    """exp([v]x) of one rotation vector (Rodrigues), as rotations.expm."""
    t2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    if t2 < _SMALL:
        a = 1 - t2 / 6 + t2 * t2 / 120 - t2 * t2 * t2 / 5040
        b = 0.5 - t2 / 24 + t2 * t2 / 720 - t2 * t2 * t2 / 40320
    else:
        t = math.sqrt(t2)
        a = math.sin(t) / t
        b = (1 - math.cos(t)) / t2
    k = np.empty((3, 3))
    _skew(v, k)
    kk = np.empty((3, 3))
    _mm(k, k, kk)
    for i in range(3):
        for j in range(3):
            out[i, j] = a * k[i, j] + b * kk[i, j]
        out[i, i] += 1.0


@jit
def apply_increment(x, r, inc):
    """x += inc[:, :3] and R <- exp([inc[:, 3:]]x) R for every node (in place)."""
    e = np.empty((3, 3))
    tmp = np.empty((3, 3))
    for n in range(x.shape[0]):
        for i in range(3):
            x[n, i] += inc[n, i]
        expm_real(inc[n, 3:], e)
        _mm(e, r[n], tmp)
        r[n, :, :] = tmp


@jit
def increment(xa, ra, xb, rb, out):
    """Generalised increment (n, 6) from state a to b: translations and spatial rotation vectors
    log(R_b R_a^T), as model._increment."""
    for n in range(xa.shape[0]):
        for i in range(3):
            out[n, i] = xb[n, i] - xa[n, i]
        w, v = _quat(_mbt9(_m9(rb[n]), _m9(ra[n])))
        phi = _logq(w, v)
        for i in range(3):
            out[n, 3 + i] = phi[i]


# --------------------------------------------------------------------------- beams

@jit
def _fibre_real(e, h, sy, su, eps, ep_old, alpha_old):
    """1D return mapping (beam.fibre_stress) of one fibre: (sigma, ep, alpha), in real arithmetic
    (the fibres run in the unperturbed evaluation only)."""
    s_tr = e * (eps - ep_old)
    sgn = 1.0 if s_tr >= 0 else -1.0
    a_tr = s_tr * sgn
    sy_old = min(sy + h * alpha_old, su)
    f_tr = a_tr - sy_old
    dg = 0.0
    if f_tr > 0:
        dg_h = f_tr / (e + h)
        if (sy + h * (alpha_old + dg_h)) > su:
            dg = (a_tr - su) / e
        else:
            dg = dg_h
    return s_tr - e * dg * sgn, ep_old + dg * sgn, alpha_old + dg


@jit
def _beam_rotations(r1, r2, frame):
    """The rotation-only part of a beam evaluation (beam.strains, beam.bmatrix): the second
    triad L2, the mid triad Lm, J_r(phi/2), Ki = J_r^-1(phi) L2^T, pm = J_r(phi/2) J_r^-1(phi) L2^T
    (9-tuples) and the relative rotation vector phi."""
    fr = _m9(frame)
    l1 = _mm9(_m9(r1), fr)
    l2 = _mm9(_m9(r2), fr)
    w, v = _quat(_mtm9(l1, l2))   # one quaternion for the log and the half rotation
    phi = _logq(w, v)
    lm = _mm9(l1, _half_rotation_q(w, v))
    jinv, jh = _jr_pair(phi)
    return l2, lm, jh, _mbt9(jinv, l2), _mbt9(_mm9(jh, jinv), l2), phi


@jit
def _beam_forces(x1, x2, length, cg, ck, plastic, fy, fw, mat, ep_old, alpha_old,
                 f, strain, sig, ep, alpha, rot, dsec):
    """The rest of one beam evaluation (after _beam_rotations): strains, resultants and the
    forces f = L0 B^T s (12,); returns (v, s0, s1): Lm^T (x2 - x1) and the stress resultants.
    A fibre section runs its fibres (return mapping) and leaves the consistent tangent dsec
    (3, 3) of its resultants (N, M1, M2) with respect to (extension, curvature 1, curvature 2)
    for _beam_k2."""
    l2, lm, jh, ki, pm, phi = rot
    d0, d1, d2 = x2[0] - x1[0], x2[1] - x1[1], x2[2] - x1[2]
    v = (lm[0] * d0 + lm[3] * d1 + lm[6] * d2, lm[1] * d0 + lm[4] * d1 + lm[7] * d2,
         lm[2] * d0 + lm[5] * d1 + lm[8] * d2)
    for i in range(3):
        strain[i] = _divr(v[i], length)
        strain[3 + i] = _divr(phi[i], length)
    strain[2] -= 1.0
    if plastic:
        e, hh, sy, su = mat[0], mat[1], mat[2], mat[3]
        for r in range(3):
            for c in range(3):
                dsec[r, c] = 0.0
        e_t_hard = e - e * e / (e + hh)
        nr = 0.0
        m1r = 0.0
        m2r = 0.0
        s2, s3, s4 = strain[2], strain[3], strain[4]
        for p in range(fw.shape[0]):
            eps_r = s2 + s3 * fy[p, 1] - s4 * fy[p, 0]
            sg, e_p, a_p = _fibre_real(e, hh, sy, su, eps_r, ep_old[p], alpha_old[p])
            sig[p] = sg
            ep[p] = e_p
            alpha[p] = a_p
            nr += sg * fw[p]
            m1r += (sg * fy[p, 1]) * fw[p]
            m2r += -(sg * fy[p, 0]) * fw[p]
            # the fibre's tangent modulus, as the complex step of _fibre gives it
            s_tr = e * (eps_r - ep_old[p])
            a_tr = abs(s_tr)
            sy_old = min(sy + hh * alpha_old[p], su)
            if a_tr - sy_old <= 0:
                et = e
            elif (sy + hh * (alpha_old[p] + (a_tr - sy_old) / (e + hh))) > su:
                et = 0.0
            else:
                et = e_t_hard
            yv0, yv1, yv2 = 1.0, fy[p, 1], -fy[p, 0]
            wt = et * fw[p]
            dsec[0, 0] += wt * yv0 * yv0
            dsec[0, 1] += wt * yv0 * yv1
            dsec[0, 2] += wt * yv0 * yv2
            dsec[1, 1] += wt * yv1 * yv1
            dsec[1, 2] += wt * yv1 * yv2
            dsec[2, 2] += wt * yv2 * yv2
        dsec[1, 0] = dsec[0, 1]
        dsec[2, 0] = dsec[0, 2]
        dsec[2, 1] = dsec[1, 2]
        s0 = (cg[0] * strain[0], cg[1] * strain[1], nr)
        s1 = (m1r, m2r, ck[2] * strain[5])
    else:
        s0 = (strain[0] * cg[0], strain[1] * cg[1], strain[2] * cg[2])
        s1 = (strain[3] * ck[0], strain[4] * ck[1], strain[5] * ck[2])
    # B^T s with B = [[-Lm^T, [v]x Lm^T - A, Lm^T, A], [0, -Ki, 0, Ki]] / L0 (beam.bmatrix),
    # A = [v]x J_r(phi/2) J_r^-1(phi) L2^T / 2; f = L0 B^T s
    vh = _skew9(v)
    a = _mm9(vh, pm)
    vl = _mbt9(vh, lm)
    for j in range(3):
        fu = 0.0    # sum_i Lm^T[i, j] s_i = (Lm s)_j
        fa = 0.0
        fk = 0.0
        fv = 0.0
        for i in range(3):
            fu += lm[3 * j + i] * s0[i]
            fa += (0.5 * a[3 * i + j]) * s0[i]
            fk += ki[3 * i + j] * s1[i]
            fv += vl[3 * i + j] * s0[i]
        f[j] = -fu
        f[3 + j] = fv - fa - fk
        f[6 + j] = fu
        f[9 + j] = fa + fk
    return v, s0, s1


@jit
def _cr(a, b):
    """a x b of 3-tuples"""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@jit
def _mv9(m, y):
    """m y for a 9-tuple m"""
    return (m[0] * y[0] + m[1] * y[1] + m[2] * y[2], m[3] * y[0] + m[4] * y[1] + m[5] * y[2],
            m[6] * y[0] + m[7] * y[1] + m[8] * y[2])


@jit
def _mtv9(m, y):
    """m^T y for a 9-tuple m"""
    return (m[0] * y[0] + m[3] * y[1] + m[6] * y[2], m[1] * y[0] + m[4] * y[1] + m[7] * y[2],
            m[2] * y[0] + m[5] * y[1] + m[8] * y[2])


@jit
def _d_jtv(phi, dphi, y, c1, dc1, c2, dc2):
    """dJ^T y for J = I + c1 K + c2 K^2, K = [phi]x, along dphi (dK = [dphi]x), dc1 and dc2 the
    coefficients' derivatives: dJ^T y = -(dc1 K + c1 dK) y + dc2 K^2 y + c2 (K dK + dK K) y."""
    t0 = _cr(dphi, y)       # dK y
    t1 = _cr(phi, y)        # K y
    t2 = _cr(phi, t1)       # K K y
    t3 = _cr(phi, t0)       # K dK y
    t4 = _cr(dphi, t1)      # dK K y
    return (-(dc1 * t1[0] + c1 * t0[0]) + dc2 * t2[0] + c2 * (t3[0] + t4[0]),
            -(dc1 * t1[1] + c1 * t0[1]) + dc2 * t2[1] + c2 * (t3[1] + t4[1]),
            -(dc1 * t1[2] + c1 * t0[2]) + dc2 * t2[2] + c2 * (t3[2] + t4[2]))


@jit
def _dki_t(phi, dphi, y, c, dc2, l2, ki, j):
    """dKi^T y along the spin dtheta = e_j of node 2, Ki = J_r^-1(phi) L2^T:
    dKi^T y = L2 (dJ_r^-1^T y) + e_j x (Ki^T y) (dL2^T = -L2^T [e_j]x)."""
    o0, o1, o2 = _mv9(l2, _d_jtv(phi, dphi, y, 0.5, 0.0, c, dc2))
    p = _mtv9(ki, y)
    if j == 0:
        o1 -= p[2]
        o2 += p[1]
    elif j == 1:
        o0 += p[2]
        o2 -= p[0]
    else:
        o0 -= p[1]
        o1 += p[0]
    return (o0, o1, o2)


@jit
def _beam_k2(length, cg, ck, plastic, rot, v, s0, s1, dsec, k2):
    """The second node's tangent columns k2 (12, 6) of one beam, analytically from the
    unperturbed evaluation's quantities (``rot`` of _beam_rotations, v, s0, s1 of _beam_forces;
    dsec of a fibre section): the derivative of f = L0 B^T s along the translations and the spatial spins
    of node 2 (R2 <- (I + [dtheta]x) R2, the complex step's directions), with
    dphi = Ki dtheta, dLm = Lm [w]x for w = pm dtheta / 2, dL2 = [dtheta]x L2 and
    dv = Lm^T dx + v x w; the coefficients of J_r^-1(phi) and J_r(phi/2) are differentiated by
    a scalar complex step. 3-vectors and 3x3 matrices are tuples here (registers, not arrays)."""
    l2, lm, jh, ki, pm, phi = rot
    t2 = phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]
    c = _jr_inv_c(t2)
    dc = _jr_inv_c(complex(t2, H_CS)).imag / H_CS
    a, b = _jr_half_ab(0.25 * t2)
    ac, bc = _jr_half_ab(complex(0.25 * t2, H_CS))
    da, db = ac.imag / H_CS, bc.imag / H_CS     # with respect to |phi/2|^2
    sv = _cr(s0, v)                    # vl^T s0 = Lm (s0 x v), a^T s0 = pm^T (s0 x v) / 2
    jsv = _mtv9(jh, sv)
    zero = (0.0, 0.0, 0.0)
    for col in range(6):
        rot = col >= 3
        j = col - 3
        if rot:
            dphi = (ki[j], ki[3 + j], ki[6 + j])
            w = (0.5 * pm[j], 0.5 * pm[3 + j], 0.5 * pm[6 + j])
            dv = _cr(v, w)
        else:
            dphi = zero
            w = zero
            dv = (lm[3 * col], lm[3 * col + 1], lm[3 * col + 2])
        # the strains' and the resultants' derivatives
        e0, e1, e2 = dv[0] / length, dv[1] / length, dv[2] / length
        k0, k1, kz = dphi[0] / length, dphi[1] / length, dphi[2] / length
        if plastic:
            ds0 = (cg[0] * e0, cg[1] * e1, dsec[0, 0] * e2 + dsec[0, 1] * k0 + dsec[0, 2] * k1)
            ds1 = (dsec[1, 0] * e2 + dsec[1, 1] * k0 + dsec[1, 2] * k1,
                   dsec[2, 0] * e2 + dsec[2, 1] * k0 + dsec[2, 2] * k1, ck[2] * kz)
        else:
            ds0 = (cg[0] * e0, cg[1] * e1, cg[2] * e2)
            ds1 = (ck[0] * k0, ck[1] * k1, ck[2] * kz)
        # d(Lm s0) = Lm (w x s0 + ds0)
        y = _cr(w, s0)
        u = _mv9(lm, (y[0] + ds0[0], y[1] + ds0[1], y[2] + ds0[2]))
        for i in range(3):
            k2[i, col] = -u[i]
            k2[6 + i, col] = u[i]
        # d(s0 x v), then d(vl^T s0) = Lm (w x (s0 x v) + d(s0 x v))
        y1 = _cr(ds0, v)
        y2 = _cr(s0, dv)
        dsv = (y1[0] + y2[0], y1[1] + y2[1], y1[2] + y2[2])
        y = _cr(w, sv)
        u = _mv9(lm, (y[0] + dsv[0], y[1] + dsv[1], y[2] + dsv[2]))
        # d(a^T s0) = (dpm^T (s0 x v) + pm^T d(s0 x v)) / 2 and d(ki^T s1) = dki^T s1 + ki^T ds1
        dpa = _mtv9(pm, dsv)
        dk = _mtv9(ki, ds1)
        if rot:
            dt2 = 2.0 * (phi[0] * dphi[0] + phi[1] * dphi[1] + phi[2] * dphi[2])
            y = _dki_t(phi, dphi, s1, c, dc * dt2, l2, ki, j)
            dk = (dk[0] + y[0], dk[1] + y[1], dk[2] + y[2])
            # dpm^T sv = dki^T (jh^T sv) + ki^T (dJh^T sv), pm = jh ki, J_r(phi/2) = I - a K/2 + b K^2/4
            y = _dki_t(phi, dphi, jsv, c, dc * dt2, l2, ki, j)
            dpa = (dpa[0] + y[0], dpa[1] + y[1], dpa[2] + y[2])
            dth = 0.25 * dt2
            y = _mtv9(ki, _d_jtv(phi, dphi, sv, -0.5 * a, -0.5 * da * dth, 0.25 * b, 0.25 * db * dth))
            dpa = (dpa[0] + y[0], dpa[1] + y[1], dpa[2] + y[2])
        for i in range(3):
            g = 0.5 * dpa[i] + dk[i]
            k2[3 + i, col] = u[i] - g
            k2[9 + i, col] = g


@jit
def _full_tangent(k2, f, x1, x2, ke):
    """Element tangent (12, 12) from its second-node columns k2 (12, 6), as structure._full_tangent."""
    sx = np.empty((3, 3))
    dx = np.empty(3)
    for i in range(3):
        dx[i] = x1[i] - x2[i]
    _skew(dx, sx)
    for row in range(12):
        b = 3 * (row // 3)
        fb0, fb1, fb2 = f[b], f[b + 1], f[b + 2]
        c = row - b
        # skew of the row's force block, row c
        if c == 0:
            fh0, fh1, fh2 = 0.0, -fb2, fb1
        elif c == 1:
            fh0, fh1, fh2 = fb2, 0.0, -fb0
        else:
            fh0, fh1, fh2 = -fb1, fb0, 0.0
        for j in range(3):
            ku = k2[row, j]
            kw = k2[row, 3 + j]
            kusx = k2[row, 0] * sx[0, j] + k2[row, 1] * sx[1, j] + k2[row, 2] * sx[2, j]
            fh = fh0 if j == 0 else (fh1 if j == 1 else fh2)
            ke[row, j] = -ku
            ke[row, 3 + j] = -fh - kw - kusx
            ke[row, 6 + j] = ku
            ke[row, 9 + j] = kw


@jit
def beam_set(x, r, bs, lo, hi, ep_old, alpha_old, tangent, f_glob, k_glob, strain_out, sig_out, ep_out, alpha_out):
    """Beam elements lo..hi-1 of a beam set: adds their forces into f_glob (ndof,) and, when
    ``tangent``, their tangents into k_glob (ndof, ndof); writes the strains (n, 6) and, for
    fibre sections, the trial fibre stress, plastic strain and hardening (flat, as the committed
    ep_old and alpha_old).

    ``bs`` (elements.BeamSet.arrays) packs one or more beam groups in assembly order: per element
    nodes (n, 2), dofs (n, 12), frame (n, 3, 3), length (n,), cg and ck (n, 3), its group (n,)
    and the offset of its fibres in the flat fibre arrays (n,); per group plastic (g,), the
    range of its fibres' points in fy (m, 2) and fw (m,) (g + 1,), and (E, H, yield, failure)
    (g, 4)."""
    nodes, dofs, frame, length, cg, ck, egroup, eoff, gplastic, gfib, fy, fw, gmat = bs
    nfmax = 0
    for g in range(gplastic.shape[0]):
        nfmax = max(nfmax, gfib[g + 1] - gfib[g])
    k2 = np.empty((12, 6))
    f0 = np.empty(12)
    ke = np.empty((12, 12))
    dsec = np.zeros((3, 3))
    strain = np.empty(6)
    for el in range(lo, hi):
        a, b = nodes[el, 0], nodes[el, 1]
        g = egroup[el]
        plastic = gplastic[g] != 0
        p0, nf, o = gfib[g], gfib[g + 1] - gfib[g], eoff[el]
        fyg, fwg = fy[p0:p0 + nf], fw[p0:p0 + nf]
        rot = _beam_rotations(r[a], r[b], frame[el])
        v, s0, s1 = _beam_forces(x[a], x[b], length[el], cg[el], ck[el], plastic, fyg, fwg, gmat[g], ep_old[o:o + nf],
                                 alpha_old[o:o + nf], f0, strain, sig_out[o:o + nf], ep_out[o:o + nf],
                                 alpha_out[o:o + nf], rot, dsec)
        for i in range(12):
            f_glob[dofs[el, i]] += f0[i]
        for i in range(6):
            strain_out[el, i] = strain[i]
        if not tangent:
            continue
        _beam_k2(length[el], cg[el], ck[el], plastic, rot, v, s0, s1, dsec, k2)
        _full_tangent(k2, f0, x[a], x[b], ke)
        for i in range(12):
            for j in range(12):
                k_glob[dofs[el, i], dofs[el, j]] += ke[i, j]


# --------------------------------------------------------------------------- cohesive layer

@jit
def _cohesive_point(law, g0, g1, g2, d_old, dv_old, dt_s):
    """cohesive.update at one point; law = (K, dn, ds, G1, G2, bk?, exponent, viscosity).
    Returns (t0, t1, t2, d, dv, delta, d0, df) in the openings' number type."""
    k, dn, ds, gi, gii, bk, ex, eta = law[0], law[1], law[2], law[3], law[4], law[5], law[6], law[7]
    zero = _zero_like(g0)
    gn = g2 if g2.real > 0 else zero
    gs2 = g0 * g0 + g1 * g1
    d2 = gn * gn + gs2
    if d2.real > _TINY:
        delta = _sqrt(d2)
        m_n = _div(gn * gn, d2)
        m_s = _div(gs2, d2)
    else:
        delta = zero
        m_n = _real_like(1.0, g0)
        m_s = zero
    d0 = _div(_real_like(dn * ds, g0), _sqrt(ds * ds * m_n + dn * dn * m_s))
    if bk == 0.0:
        pn = _pow(_divr(m_n, gi), ex) if m_n.real > 0 else zero
        ps = _pow(_divr(m_s, gii), ex) if m_s.real > 0 else zero
        gc = _pow(pn + ps, -1.0 / ex)
    else:
        b = _pow(m_s, ex) if m_s.real > 0 else zero
        gc = gi + (gii - gi) * b
    df = _div(2.0 * gc, k * d0)
    if delta.real > d0.real:
        d_trial = _div(df * (delta - d0), delta * (df - d0))
    else:
        d_trial = zero
    if d_trial.real > 1.0:
        d_trial = _real_like(1.0, g0)
    d = d_trial if d_trial.real > d_old.real else _real_like(d_old, g0)
    if eta > 0:
        rr = dt_s / eta
        dv = _divr(dv_old + rr * d, 1.0 + rr)
    else:
        dv = d
    s = 1.0 - dv
    return (s * k * g0, s * k * g1, s * k * g2 if g2.real > 0 else k * g2, d, dv, delta, d0, df)


@jit
def _layer_face(rj, frame, offset, y, lam, ccs):
    """The branch face's part of _layer_eval, which a perturbation of the stalk node T leaves
    unchanged: its frame lam = R_J E_L and, per point, cc = R_J (o + E_L Y) (np, 3)."""
    _mm(rj, frame, lam)
    oy = np.empty(3)
    for p in range(y.shape[0]):
        for i in range(3):
            oy[i] = offset[i] + (y[p, 0] * frame[i, 0] + y[p, 1] * frame[i, 1] + y[p, 2] * frame[i, 2])
        for i in range(3):
            ccs[p, i] = rj[i, 0] * oy[0] + rj[i, 1] * oy[1] + rj[i, 2] * oy[2]


@jit
def _layer_eval(xj, lam, ccs, xt, rt, frame, y, w, law, d_old, dv_old, dt_s, f, pts):
    """layer.internal_force: forces f (12,) on (u_J, w_J, u_T, w_T); pts (np, 11) =
    (g0, g1, g2, t0, t1, t2, d, dv, delta, d0, df) per point; lam, ccs from _layer_face."""
    rte = np.empty((3, 3))
    _mm(rt, frame, rte)
    r9, l9 = _m9(rte), _m9(lam)
    for i in range(12):
        f[i] = 0.0
    for p in range(w.shape[0]):
        bb = _mv9(r9, (y[p, 0], y[p, 1], y[p, 2]))
        aa = (xt[0] + bb[0] - xj[0] - ccs[p, 0], xt[1] + bb[1] - xj[1] - ccs[p, 1], xt[2] + bb[2] - xj[2] - ccs[p, 2])
        g0, g1, g2 = _mtv9(l9, aa)
        res = _cohesive_point(law, g0, g1, g2, d_old[p], dv_old[p], dt_s)
        tau = _mv9(l9, (res[0], res[1], res[2]))
        tau = (tau[0] * w[p], tau[1] * w[p], tau[2] * w[p])
        ac0, ac1, ac2 = aa[0] + ccs[p, 0], aa[1] + ccs[p, 1], aa[2] + ccs[p, 2]
        f[6] += tau[0]
        f[7] += tau[1]
        f[8] += tau[2]
        f[9] += bb[1] * tau[2] - bb[2] * tau[1]
        f[10] += bb[2] * tau[0] - bb[0] * tau[2]
        f[11] += bb[0] * tau[1] - bb[1] * tau[0]
        f[3] -= ac1 * tau[2] - ac2 * tau[1]
        f[4] -= ac2 * tau[0] - ac0 * tau[2]
        f[5] -= ac0 * tau[1] - ac1 * tau[0]
        pts[p, 0] = g0
        pts[p, 1] = g1
        pts[p, 2] = g2
        for i in range(8):
            pts[p, 3 + i] = res[i]
    for i in range(3):
        f[i] = -f[6 + i]


@jit
def _cohesive_tangent(law, g0, g1, g2, d_old, dv_old, dt_s, pt, dmat):
    """dmat (3, 3) = d traction / d opening at one point, from its real outputs pt (see
    _layer_eval): while the damage grows (the trial damage beyond onset lies above the
    committed one and below 1) by three complex steps of the law, else in closed form
    (constant damage: the secant stiffness, full stiffness in normal compression)."""
    k = law[0]
    delta, d0, df = pt[8], pt[9], pt[10]
    growing = False
    if delta > d0:
        d_trial = df * (delta - d0) / (delta * (df - d0))
        growing = d_trial <= 1.0 and d_trial > d_old
    if growing:
        h = 1j * H_CS
        for m in range(3):
            resc = _cohesive_point(law, g0 + (h if m == 0 else 0.0), g1 + (h if m == 1 else 0.0),
                                   g2 + (h if m == 2 else 0.0), d_old, dv_old, dt_s)
            for i in range(3):
                dmat[i, m] = resc[i].imag / H_CS
        return
    s = (1.0 - pt[7]) * k
    for i in range(3):
        for m in range(3):
            dmat[i, m] = 0.0
    dmat[0, 0] = s
    dmat[1, 1] = s
    dmat[2, 2] = s if g2 > 0 else k


@jit
def _layer_k2(lam, ccs, xj, xt, rt, frame, y, w, law, d_old, dv_old, dt_s, pts, k2):
    """The stalk node T's tangent columns k2 (12, 6) of the layer, analytically from the real
    evaluation's per-point outputs pts: along a translation dx of T the opening changes by
    da = dx, along a spin dtheta by da = db = dtheta x b (b = R_T E_L Y); the traction by
    lam D lam^T da (D: _cohesive_tangent), and the forces as _layer_eval sums them.
    3-vectors and 3x3 matrices are tuples (registers) inside the loop over points."""
    rte = np.empty((3, 3))
    _mm(rt, frame, rte)
    r9, l9 = _m9(rte), _m9(lam)
    dmat = np.empty((3, 3))
    for i in range(12):
        for c in range(6):
            k2[i, c] = 0.0
    for p in range(w.shape[0]):
        _cohesive_tangent(law, pts[p, 0], pts[p, 1], pts[p, 2], d_old[p], dv_old[p], dt_s, pts[p], dmat)
        wp = w[p]
        # G = lam D lam^T w: d tau / d a
        g9 = _mbt9(_mm9(l9, _m9(dmat)), l9)
        g9 = (g9[0] * wp, g9[1] * wp, g9[2] * wp, g9[3] * wp, g9[4] * wp, g9[5] * wp, g9[6] * wp, g9[7] * wp, g9[8] * wp)
        bb = _mv9(r9, (y[p, 0], y[p, 1], y[p, 2]))
        ac = (xt[0] + bb[0] - xj[0], xt[1] + bb[1] - xj[1], xt[2] + bb[2] - xj[2])     # a + c
        tau = _mv9(l9, (pts[p, 3], pts[p, 4], pts[p, 5]))
        tau = (tau[0] * wp, tau[1] * wp, tau[2] * wp)
        for c in range(6):
            if c == 0:
                da = (1.0, 0.0, 0.0)
            elif c == 1:
                da = (0.0, 1.0, 0.0)
            elif c == 2:
                da = (0.0, 0.0, 1.0)
            elif c == 3:     # e_j x b
                da = (0.0, -bb[2], bb[1])
            elif c == 4:
                da = (bb[2], 0.0, -bb[0])
            else:
                da = (-bb[1], bb[0], 0.0)
            dtau = _mv9(g9, da)
            k2[6, c] += dtau[0]
            k2[7, c] += dtau[1]
            k2[8, c] += dtau[2]
            # d(b x tau) = db x tau + b x dtau (db = da for a spin, 0 for a translation)
            k2[9, c] += bb[1] * dtau[2] - bb[2] * dtau[1]
            k2[10, c] += bb[2] * dtau[0] - bb[0] * dtau[2]
            k2[11, c] += bb[0] * dtau[1] - bb[1] * dtau[0]
            # d((a + c) x tau) = da x tau + (a + c) x dtau
            k2[3, c] -= (da[1] * tau[2] - da[2] * tau[1]) + (ac[1] * dtau[2] - ac[2] * dtau[1])
            k2[4, c] -= (da[2] * tau[0] - da[0] * tau[2]) + (ac[2] * dtau[0] - ac[0] * dtau[2])
            k2[5, c] -= (da[0] * tau[1] - da[1] * tau[0]) + (ac[0] * dtau[1] - ac[1] * dtau[0])
            if c >= 3:
                k2[9, c] += da[1] * tau[2] - da[2] * tau[1]
                k2[10, c] += da[2] * tau[0] - da[0] * tau[2]
                k2[11, c] += da[0] * tau[1] - da[1] * tau[0]
    for i in range(3):
        for c in range(6):
            k2[i, c] = -k2[6 + i, c]


@jit
def layer(x, r, nj, nt, dofs, frame, offset, y, w, law, d_old, dv_old, dt_s, tangent, f_glob, k_glob, pts_out):
    """The cohesive layer between nodes nj and nt (element DOFs ``dofs`` (12,)): adds its
    forces into f_glob and, when ``tangent``, its tangent into k_glob (analytic, _layer_k2);
    writes the per-point outputs (np, 11) (see _layer_eval)."""
    npnt = w.shape[0]
    lam = np.empty((3, 3))
    ccs = np.empty((npnt, 3))
    _layer_face(r[nj], frame, offset, y, lam, ccs)
    f0 = np.empty(12)
    _layer_eval(x[nj], lam, ccs, x[nt], r[nt], frame, y, w, law, d_old, dv_old, dt_s, f0, pts_out)
    for i in range(12):
        f_glob[dofs[i]] += f0[i]
    if not tangent:
        return
    k2 = np.empty((12, 6))
    _layer_k2(lam, ccs, x[nj], x[nt], r[nt], frame, y, w, law, d_old, dv_old, dt_s, pts_out, k2)
    ke = np.empty((12, 12))
    _full_tangent(k2, f0, x[nj], x[nt], ke)
    for i in range(12):
        for j in range(12):
            k_glob[dofs[i], dofs[j]] += ke[i, j]


@jit
def _free_energy(k, g0, g1, g2, dv):
    """cohesive.free_energy at one point (N/mm)."""
    gp = max(g2, 0.0)
    gm = min(g2, 0.0)
    return 0.5 * k * ((1.0 - dv) * (gp * gp + (g0 * g0 + g1 * g1)) + gm * gm)


@jit
def layer_dissipation(k, w, g_old, t_old, g_new, t_new, dv_old, dv_new, d0, df):
    """What the layer dissipated over a step (N mm), as elements.LayerElement.dissipation:
    (the work of the tractions minus the change of the stored energy, its fracture part: the
    increment of cohesive.fracture_potential)."""
    total = 0.0
    fracture = 0.0
    for p in range(w.shape[0]):
        work = 0.0
        for i in range(3):
            work += 0.5 * (t_old[p, i] + t_new[p, i]) * (g_new[p, i] - g_old[p, i])
        dpsi = _free_energy(k, g_new[p, 0], g_new[p, 1], g_new[p, 2], dv_new[p]) \
            - _free_energy(k, g_old[p, 0], g_old[p, 1], g_old[p, 2], dv_old[p])
        total += w[p] * (work - dpsi)
        a, b = d0[p], df[p]
        c = 0.5 * k * a * a * b * b / (b - a)
        fracture += w[p] * (c / (b - dv_new[p] * (b - a)) - c / (b - dv_old[p] * (b - a)))
    return total, fracture


@jit
def plastic_work(length, fw, sig_old, sig_new, ep_old, ep_new):
    """Plastic work of a fibre section over a step (N mm): sum over elements and fibres of
    L w (sigma_old + sigma_new) / 2 (ep_new - ep_old) (trapezoid), as elements.BeamElements.dissipation."""
    total = 0.0
    for e in range(sig_new.shape[0]):
        for p in range(sig_new.shape[1]):
            total += length[e] * fw[p] * 0.5 * (sig_old[e, p] + sig_new[e, p]) * (ep_new[e, p] - ep_old[e, p])
    return total


# --------------------------------------------------------------------------- the linear solve

@jit
def band_lu(a, kl, ku, piv):
    """In-place LU with partial pivoting of a dense-stored band matrix (lower bandwidth kl, upper
    ku; LAPACK's gbtrf in dense storage): fill stays within kl + ku above the diagonal. Returns
    False for a zero pivot. Each row's elimination stops at the last column that can be nonzero
    there (``ext``: its own band, widened by the rows eliminated into it or swapped with it), so
    the work follows the fill pivoting really makes; the skipped products are exact zeros."""
    n = a.shape[0]
    ext = np.empty(n, np.int64)
    for i in range(n):
        ext[i] = min(n - 1, i + ku)
    for k in range(n):
        last = min(n - 1, k + kl)
        p = k
        best = abs(a[k, k])
        for i in range(k + 1, last + 1):
            if abs(a[i, k]) > best:
                best = abs(a[i, k])
                p = i
        piv[k] = p
        if best == 0.0 or not math.isfinite(best):
            return False
        if p != k:   # swap the U part only (gbtrf): L's columns stay, so the solve interleaves the swaps
            for j in range(k, max(ext[k], ext[p]) + 1):
                tmp = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = tmp
            e = ext[k]
            ext[k] = ext[p]
            ext[p] = e
        jmax = ext[k]
        inv = 1.0 / a[k, k]
        for i in range(k + 1, last + 1):
            lik = a[i, k] * inv
            a[i, k] = lik
            if lik != 0.0:
                for j in range(k + 1, jmax + 1):
                    a[i, j] -= lik * a[k, j]
                if jmax > ext[i]:
                    ext[i] = jmax
    return True


@jit
def band_solve(lu, kl, ku, piv, b):
    """Solve with the factors of band_lu; b is overwritten with the solution."""
    n = lu.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
        last = min(n - 1, k + kl)
        for i in range(k + 1, last + 1):
            b[i] -= lu[i, k] * b[k]
    for k in range(n - 1, -1, -1):
        jmax = min(n - 1, k + kl + ku)
        s = b[k]
        for j in range(k + 1, jmax + 1):
            s -= lu[k, j] * b[j]
        b[k] = s / lu[k, k]


@jit
def band_factor(k, index, a, kl, ku, piv):
    """a <- k[index][:, index] within the band, then band_lu(a): the free-free tangent in the band
    order. Only columns i - kl .. i + kl + ku of row i are copied: all that band_lu and
    band_solve read (the rest of ``a`` is never touched, so it may hold anything)."""
    n = index.shape[0]
    for i in range(n):
        ki = index[i]
        for j in range(max(0, i - kl), min(n, i + kl + ku + 1)):
            a[i, j] = k[ki, index[j]]
    return band_lu(a, kl, ku, piv)


@jit
def change_basis(f, k, row0, basis, tangent):
    """Express the three rows (and columns) row0..row0+2 of f and k in ``basis`` (columns):
    f_r <- B^T f_r, K_r. <- B^T K_r., K_.r <- K_.r B (in place)."""
    t = np.empty(3)
    for i in range(3):
        t[i] = basis[0, i] * f[row0] + basis[1, i] * f[row0 + 1] + basis[2, i] * f[row0 + 2]
    for i in range(3):
        f[row0 + i] = t[i]
    if not tangent:
        return
    n = k.shape[0]
    for c in range(n):
        for i in range(3):
            t[i] = basis[0, i] * k[row0, c] + basis[1, i] * k[row0 + 1, c] + basis[2, i] * k[row0 + 2, c]
        for i in range(3):
            k[row0 + i, c] = t[i]
    for rr in range(n):
        for i in range(3):
            t[i] = k[rr, row0] * basis[0, i] + k[rr, row0 + 1] * basis[1, i] + k[rr, row0 + 2] * basis[2, i]
        for i in range(3):
            k[rr, row0 + i] = t[i]


@jit
def layer_resultant(y, w, t, out):
    """out (6,) = resultant force (N) and moment about the disk centre (N mm) of tractions t
    (np, 3) MPa at points y (np, 3) with weights w (np,), as layer.resultant: products first,
    then the points summed in order (numpy's order for a sum over the leading axis)."""
    for i in range(6):
        out[i] = 0.0
    for p in range(w.shape[0]):
        t0, t1, t2 = t[p, 0], t[p, 1], t[p, 2]
        out[0] += t0 * w[p]
        out[1] += t1 * w[p]
        out[2] += t2 * w[p]
        out[3] += (y[p, 1] * t2 - y[p, 2] * t1) * w[p]
        out[4] += (y[p, 2] * t0 - y[p, 0] * t2) * w[p]
        out[5] += (y[p, 0] * t1 - y[p, 1] * t0) * w[p]


@jit
def max_scaled(f, index, scale):
    """max_i |f[index[i]]| scale[i] (NaN if any is NaN): the Newton residual norm."""
    m = 0.0
    for i in range(index.shape[0]):
        v = abs(f[index[i]]) * scale[i]
        if v != v:
            return v
        if v > m:
            m = v
    return m



# --------------------------------------------------------------------------- point loads and joints
# Element groups other than beams and the layer that an effect adds ("extras"): each is one row of
# ``ex`` = (kind (ne,), dofs (ne, 12), par (ne, 8), hist (ne,), out (ne, 8)), evaluated by
# ``extra`` in the system's order. A dead load (fruit_weight): dofs[:3] its node's translations,
# par = (load (3) N, x0 (3) mm, load factor), out[:3] = its node's displacement. A slip joint
# (grip_slip): dofs the driven node G's six then the fruit node F's six, par = (twist axis d (3),
# k_trans N/mm, k_rot N mm/rad, slip torque T_s N mm), hist the committed slip angle (rad), out =
# (theta (3) rad, gap x_F - x_G (3) mm, slip angle rad, moment about d N mm).
EXTRA_DEAD_LOAD = 0
EXTRA_SLIP_JOINT = 1

# asin' = 1 / sqrt(1 - a^2)
_asin = _generic("asin z", lambda z: complex(math.asin(z.real), z.imag / math.sqrt(1.0 - z.real * z.real)),
                 lambda z: math.asin(z))


@jit
def _rodrigues_real(d, phi, out):
    """exp([d phi]x) for a unit axis d and a real angle phi (grip_slip._rodrigues)."""
    kd = np.empty((3, 3))
    _skew(d, kd)
    s, c1 = math.sin(phi), 1.0 - math.cos(phi)
    for i in range(3):
        for j in range(3):
            kk = kd[i, 0] * kd[0, j] + kd[i, 1] * kd[1, j] + kd[i, 2] * kd[2, j]
            out[i, j] = (1.0 if i == j else 0.0) + s * kd[i, j] + c1 * kk


@jit
def _slip_response(xg, xf, rg, rf, a, d, k_t, k_r, t_s, slip_old, forces, theta):
    """The slip joint's forces (12,) on G and F (N, N mm) at one configuration, in the number type
    of the inputs (real, or complex for a complex step), for the committed slip angle, whose
    rotation about d is ``a``; theta (3,) <- F's elastic rotation from the slipped grip (rad).
    Returns (slip angle, moment about d): elastic up to |M| = T_s, then sliding at T_s (a return
    mapping on the slip angle). grip_slip.SlipJoint's docstring has the mechanics."""
    ref = np.empty_like(rg)                       # the grip as slipped so far, R_G A
    _mm(rg, a, ref)
    m = np.empty_like(rf)                         # ref^T R_F
    for i in range(3):
        for j in range(3):
            m[i, j] = ref[0, i] * rf[0, j] + ref[1, i] * rf[1, j] + ref[2, i] * rf[2, j]
    th0 = 0.5 * (m[2, 1] - m[1, 2])
    th1 = 0.5 * (m[0, 2] - m[2, 0])
    th2 = 0.5 * (m[1, 0] - m[0, 1])
    along = th0 * d[0] + th1 * d[1] + th2 * d[2]
    twist = _asin(along)                          # the angle about d (a step turns it < pi/2)
    trial = k_r * twist
    if abs(trial.real) <= t_s:
        moment = trial
        slip = slip_old
    else:                                         # sliding: the moment stays at T_s
        moment = _real_like(math.copysign(t_s, trial.real), trial)
        slip = slip_old + (twist.real - moment.real / k_r)
    g0 = k_r * (th0 - along * d[0]) + moment * d[0]
    g1 = k_r * (th1 - along * d[1]) + moment * d[1]
    g2 = k_r * (th2 - along * d[2]) + moment * d[2]
    for i in range(3):
        m_f = ref[i, 0] * g0 + ref[i, 1] * g1 + ref[i, 2] * g2
        f_t = k_t * (xf[i] - xg[i])
        forces[i] = -f_t
        forces[3 + i] = -m_f
        forces[6 + i] = f_t
        forces[9 + i] = m_f
    theta[0] = (th0 - along * d[0]) + twist * d[0]
    theta[1] = (th1 - along * d[1]) + twist * d[1]
    theta[2] = (th2 - along * d[2]) + twist * d[2]
    return slip, moment.real


@jit
def slip_joint(x, r, dofs, par, slip_old, tangent, f_glob, k_glob, out):
    """One slip joint (grip_slip.SlipJoint): adds its forces into f_glob and, when ``tangent``,
    their complex-step derivative (twelve perturbations: G's and F's translations, and their
    spatial spins R <- (I + [dv]x) R) into k_glob; out (8,) as ``ex``'s out."""
    g, fn = dofs[0] // 6, dofs[6] // 6
    d = par[0:3]
    k_t, k_r, t_s = par[3], par[4], par[5]
    a = np.empty((3, 3))
    _rodrigues_real(d, slip_old, a)
    forces = np.empty(12)
    theta = np.empty(3)
    slip, moment = _slip_response(x[g], x[fn], r[g], r[fn], a, d, k_t, k_r, t_s, slip_old, forces, theta)
    for i in range(12):
        f_glob[dofs[i]] += forces[i]
    for i in range(3):
        out[i] = theta[i]
        out[3 + i] = x[fn, i] - x[g, i]
    out[6] = slip
    out[7] = moment
    if not tangent:
        return
    xc = np.empty((2, 3), np.complex128)
    rc = np.empty((2, 3, 3), np.complex128)
    fc = np.empty(12, np.complex128)
    tc = np.empty(3, np.complex128)
    dv = np.zeros(3, np.complex128)
    sk = np.empty((3, 3), np.complex128)
    for j in range(12):
        for i in range(3):
            xc[0, i] = x[g, i]
            xc[1, i] = x[fn, i]
            for c in range(3):
                rc[0, i, c] = r[g, i, c]
                rc[1, i, c] = r[fn, i, c]
        block, comp = j // 3, j % 3
        which = block // 2                        # 0: G, 1: F; translation for blocks 0, 2
        if block % 2 == 0:
            xc[which, comp] += 1j * H_CS
        else:
            dv[:] = 0.0
            dv[comp] = 1j * H_CS
            _skew(dv, sk)
            for i in range(3):
                sk[i, i] += 1.0
            _mm(sk.copy(), rc[which].copy(), rc[which])
        _slip_response(xc[0], xc[1], rc[0], rc[1], a, d, k_t, k_r, t_s, slip_old, fc, tc)
        for i in range(12):
            k_glob[dofs[i], dofs[j]] += fc[i].imag / H_CS


@jit
def extra(kind, x, r, dofs, par, hist, tangent, f_glob, k_glob, out):
    """Row ``e`` of ``ex`` (see above): its forces into f_glob, tangent into k_glob, output into out."""
    if kind == EXTRA_DEAD_LOAD:
        node = dofs[0] // 6
        for i in range(3):                       # internal minus external: a load enters negative
            f_glob[dofs[i]] -= par[6] * par[i]
            out[i] = x[node, i] - par[3 + i]
    else:
        slip_joint(x, r, dofs, par, hist, tangent, f_glob, k_glob, out)


# --------------------------------------------------------------------------- one Newton solve of a step

@jit
def _zero_blocks(k, dofs):
    """k[d, d'] = 0 for every pair of DOFs d, d' of each element (rows of ``dofs``)."""
    for e in range(dofs.shape[0]):
        for i in range(dofs.shape[1]):
            for j in range(dofs.shape[1]):
                k[dofs[e, i], dofs[e, j]] = 0.0


@jit
def assemble_system(x, r, bs, seg, lay, ex, dt_s, tangent, f, k, row0, basis, free_tilt,
                    ep_old, alpha_old, strain, sig, ep, alpha):
    """structure.assemble and model._Drive.assemble in one call, for a system of beam groups,
    one cohesive layer and extras (elements.Fused): f (ndof,) and, when ``tangent``, k (ndof,
    ndof) are overwritten. ``seg`` (ns, 3) lists the groups in the system's order, as runs of
    one kind: (0, lo, hi) the beam set's elements lo..hi-1, (1, 0, 0) the layer, (2, lo, hi) the
    extras lo..hi-1 (``ex``, see ``extra``); outputs into strain .. alpha, the layer's ``lay[10]``
    and ``ex[4]``; with ``free_tilt`` the three rows from row0 change basis (change_basis)."""
    f[:] = 0.0
    ex_kind, ex_dofs, ex_par, ex_hist, ex_out = ex
    if tangent:   # only the element blocks: no other entry of k is ever written (they stay zero)
        _zero_blocks(k, bs[1])
        _zero_blocks(k, lay[2].reshape(1, -1))
        for e in range(ex_kind.shape[0]):
            if ex_kind[e] == EXTRA_SLIP_JOINT:
                _zero_blocks(k, ex_dofs[e:e + 1])
    for s in range(seg.shape[0]):
        kind, lo, hi = seg[s, 0], seg[s, 1], seg[s, 2]
        if kind == 0:
            beam_set(x, r, bs, lo, hi, ep_old, alpha_old, tangent, f, k, strain, sig, ep, alpha)
        elif kind == 1:
            layer(x, r, lay[0], lay[1], lay[2], lay[3], lay[4], lay[5], lay[6], lay[7], lay[8], lay[9], dt_s,
                  tangent, f, k, lay[10])
        else:
            for e in range(lo, hi):
                extra(ex_kind[e], x, r, ex_dofs[e], ex_par[e], ex_hist[e], tangent, f, k, ex_out[e])
    if free_tilt:
        change_basis(f, k, row0, basis, tangent)


@jit
def apply_free(x, r, du, step, free, inc, row0, basis, free_tilt):
    """model._apply: the free-DOF increment step * du, the fruit's rotation rows in global
    components, translations added and spins R <- exp([w]x) R."""
    inc[:] = 0.0
    for i in range(free.shape[0]):
        inc[free[i]] = step * du[i]
    if free_tilt:
        t0, t1, t2 = inc[row0], inc[row0 + 1], inc[row0 + 2]
        for i in range(3):
            inc[row0 + i] = basis[i, 0] * t0 + basis[i, 1] * t1 + basis[i, 2] * t2
    apply_increment(x, r, inc.reshape(-1, 6))


@jit
def newton(x, r, bs, seg, lay, ex, dt_s, free, scale, tol, reuse_below, max_newton, row0, basis,
           free_tilt, f, k, index, perm, a, kl, ku, piv, inc, ep_old, alpha_old, strain, sig, ep, alpha):
    """model._newton for a fused system (assemble_system), in place on (x, r): returns
    (converged, iterations); f and the groups' outputs hold the last assembly. The same
    decisions in the same order as the Python loop (tangent reuse below ``reuse_below``, up to
    three halvings of a step that raises the residual, stagnation), so the same numbers."""
    n = free.shape[0]
    du = np.empty(n)
    b = np.empty(n)
    base_x = np.empty_like(x)
    base_r = np.empty_like(r)
    history = np.empty(max_newton + 1)
    full = max_newton >= 0         # (True as a run-time bool: a literal would compile the assembly twice)
    assemble_system(x, r, bs, seg, lay, ex, dt_s, full, f, k, row0, basis, free_tilt, ep_old, alpha_old,
                            strain, sig, ep, alpha)
    have_k = True
    norm = max_scaled(f, free, scale)
    history[0] = norm
    for it in range(1, max_newton + 1):
        if norm <= tol:
            return True, it - 1
        if not math.isfinite(norm) or norm > 1e9:
            return False, it
        if have_k and not band_factor(k, index, a, kl, ku, piv):
            return False, it
        for i in range(n):
            b[i] = -f[free[perm[i]]]
        band_solve(a, kl, ku, piv, b)
        for i in range(n):
            du[perm[i]] = b[i]
        for i in range(n):
            if not math.isfinite(du[i]):
                return False, it
        base_x[:] = x
        base_r[:] = r
        step = 1.0
        cheap = norm < reuse_below
        norm_new = norm
        for _ in range(4):
            apply_free(x, r, du, step, free, inc, row0, basis, free_tilt)
            assemble_system(x, r, bs, seg, lay, ex, dt_s, not cheap, f, k, row0, basis, free_tilt, ep_old,
                            alpha_old, strain, sig, ep, alpha)
            have_k = not cheap
            norm_new = max_scaled(f, free, scale)
            if norm_new < norm or it == 1 or step < 0.2:
                break
            x[:] = base_x
            r[:] = base_r
            step *= 0.5
        if cheap and norm_new > 0.1 * norm and norm_new > tol:
            assemble_system(x, r, bs, seg, lay, ex, dt_s, full, f, k, row0, basis, free_tilt, ep_old, alpha_old,
                            strain, sig, ep, alpha)
            have_k = True
        norm = norm_new
        history[it] = norm
        if it >= 4 and norm > 0.5 * history[it - 2]:
            return False, it
    return norm <= tol, max_newton


def warm_up() -> None:
    """Compile every kernel (or load it from the cache): one coarse run. ``make setup`` calls
    this so that a fresh clone's first ``rsm solve`` only loads
    the cache."""
    from .interface import LoadCase
    from .model import simulate

    simulate(LoadCase(45.0, 5.0, 1.57), fidelity="coarse")
