"""Verification 2: the co-rotational beam (solver.beam) and its assembly."""
import numpy as np
import pytest

from solver import beam, load_params
from solver.rotations import expm, skew
from solver.structure import H_CS, _element_inputs, _full_tangent, assemble, build, initial_state

EI, EA, GJ, GA = 368.0, 809.0, 263.0, 260.0
FRAME_X = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # e3 along global x


def cantilever(n, length, c_gamma=(GA, GA, EA)):
    grp = beam.BeamGroup(nodes=np.stack([np.arange(n), np.arange(1, n + 1)], 1),
                         frame=np.broadcast_to(FRAME_X, (n, 3, 3)).copy(), length_mm=np.full(n, length / n),
                         c_gamma=np.array(c_gamma, dtype=float), c_kappa=np.array([EI, EI, GJ]))
    x = np.stack([np.linspace(0, length, n + 1), np.zeros(n + 1), np.zeros(n + 1)], 1)
    r = np.broadcast_to(np.eye(3), (n + 1, 3, 3)).copy()
    return grp, x, r


def forces(grp, x, r, tangent=True):
    n1, n2 = grp.nodes[:, 0], grp.nodes[:, 1]
    ndof = 6 * len(x)
    dofs = (6 * grp.nodes[:, :, None] + np.arange(6)).reshape(grp.n, 12)
    xi = _element_inputs(x[n1], r[n1], x[n2], r[n2], tangent)
    fe, _, _, _ = beam.internal_force(grp, *xi, None)
    f = np.zeros(ndof)
    k = np.zeros((ndof, ndof))
    f0 = np.real(fe[:, 0]) if tangent else fe
    np.add.at(f, dofs, f0)
    if tangent:
        ke = _full_tangent(np.swapaxes(np.imag(fe[:, 1:]) / H_CS, 1, 2), f0, x[n1], x[n2])
        np.add.at(k, (dofs[:, :, None], dofs[:, None, :]), ke)
    return f, k


def solve_tip_load(grp, x, r, tip_dof, load, steps, rtol=1e-9):
    """Clamped at node 0, a dead load (N or N mm, global axes) on the tip's dof ``tip_dof`` (0-5:
    force x, y, z, moment x, y, z) in ``steps`` equal increments, each solved by Newton."""
    n_nodes = len(x)
    free = np.arange(6, 6 * n_nodes)
    for s in range(1, steps + 1):
        fext = np.zeros(6 * n_nodes)
        fext[6 * (n_nodes - 1) + tip_dof] = load * s / steps
        for _ in range(30):
            f, k = forces(grp, x, r)
            res = (f - fext)[free]
            if np.abs(res).max() < rtol * max(1.0, abs(load)):
                break
            du = np.linalg.solve(k[np.ix_(free, free)], -res)
            inc = np.zeros(6 * n_nodes)
            inc[free] = du
            inc = inc.reshape(-1, 6)
            x = x + inc[:, :3]
            r = expm(inc[:, 3:]) @ r
        else:
            raise AssertionError("Newton did not converge")
    return x, r


def solve_tip_moment(n, length, moment, steps):
    return solve_tip_load(*cantilever(n, length), tip_dof=4, load=moment, steps=steps)  # about global y


def elastica_tip(load_parameter):
    """Tip position (x/L, z/L) of the inextensible, unshearable cantilever (the elastica) under a dead
    tip load P across its axis, load_parameter = P L^2 / EI: EI theta'' = -P cos(theta), theta(0) = 0,
    theta'(L) = 0, shot on theta'(0)."""
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    def ends(curvature_at_clamp):
        sol = solve_ivp(lambda s, y: [y[1], -load_parameter * np.cos(y[0]), np.cos(y[0]), np.sin(y[0])],
                        (0.0, 1.0), [0.0, curvature_at_clamp, 0.0, 0.0], rtol=1e-12, atol=1e-14)
        return sol.y[:, -1]
    _, _, x_tip, z_tip = ends(brentq(lambda c: ends(c)[1], 0.0, load_parameter))
    return x_tip, z_tip


def test_end_moment_2pi_EI_over_L_rolls_the_cantilever_into_a_circle():
    length, n = 20.0, 24
    x, r = solve_tip_moment(n, length, 2 * np.pi * EI / length, steps=6)
    # the tip comes back to the clamp with its triad turned by a full circle
    assert np.linalg.norm(x[-1] - x[0]) < 0.01 * length
    assert np.abs(r[-1] - np.eye(3)).max() < 1e-6
    # every node lies on the circle of radius L / (2 pi) through the clamp
    radius = length / (2 * np.pi)
    centre = np.array([0.0, 0.0, radius]) * np.sign(x[n // 2, 2])
    assert np.allclose(np.linalg.norm(x - centre, axis=1), radius, rtol=0.01)


def test_small_end_moment_matches_linear_theory():
    length, n, m = 20.0, 16, 0.01
    x, _ = solve_tip_moment(n, length, m, steps=1)
    assert abs(x[-1, 2]) == pytest.approx(m * length ** 2 / (2 * EI), rel=1e-3)


def test_the_elastica_reference_is_bisshopp_and_druckers():
    # Bisshopp & Drucker (1945), Q. Appl. Math. 3: P L^2/EI = 1 gives a tip deflection of 0.30172 L
    # and a tip drawn in by 0.05643 L
    x_tip, z_tip = elastica_tip(1.0)
    assert z_tip == pytest.approx(0.30172, abs=1e-5)
    assert 1 - x_tip == pytest.approx(0.05643, abs=1e-5)


def test_large_tip_deflection_converges_to_the_elastica_at_second_order_in_the_element_length():
    # P L^2/EI = 2: the tip swings through half the length, far outside linear theory. The axial and
    # shear stiffnesses are raised 1000-fold so that the beam is the elastica's (their compliance
    # would move the tip by ~1e-3 L, above the finest mesh's error)
    length, load_parameter = 20.0, 2.0
    x_ref, z_ref = elastica_tip(load_parameter)
    errors = []
    for n in (4, 8, 16):
        grp, x, r = cantilever(n, length, c_gamma=(1e3 * EI,) * 3)
        x, _ = solve_tip_load(grp, x, r, tip_dof=2, load=load_parameter * EI / length ** 2, steps=8, rtol=1e-7)
        errors.append(np.hypot(x[-1, 0] / length - x_ref, x[-1, 2] / length - z_ref))
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((rates > 1.8) & (rates < 2.2)), rates
    assert errors[-1] < 5e-4


def test_axial_and_torsional_stiffness_are_EA_over_L_and_GJ_over_L():
    length = 7.0
    grp, x, r = cantilever(1, length)
    _, k = forces(grp, x, r)
    assert k[6, 6] == pytest.approx(EA / length, rel=1e-12)     # axial (x) at node 2
    assert k[9, 9] == pytest.approx(GJ / length, rel=1e-12)     # twist about x at node 2
    assert k[0, 6] == pytest.approx(-EA / length, rel=1e-12)


def test_stretching_and_twisting_give_EA_and_GJ_forces_at_large_rotation():
    length = 7.0
    grp, x, r = cantilever(1, length)
    q = expm(np.array([0.3, -1.1, 0.7]))          # carry the whole element to a rotated pose
    x = x @ q.T
    r = q[None] @ r
    x2 = x.copy()
    x2[1] = x[0] + (x[1] - x[0]) * (1 + 1e-3)
    r2 = r.copy()
    r2[1] = expm(q @ np.array([1e-3, 0, 0])) @ r[1]
    f, _ = forces(grp, x2, r2, tangent=False)
    axis = q @ np.array([1.0, 0, 0])
    assert f[6:9] @ axis == pytest.approx(EA * 1e-3, rel=1e-3)
    assert f[9:12] @ axis == pytest.approx(GJ * 1e-3 / length, rel=1e-3)


@pytest.mark.parametrize("tilt_free", [0.0, 1.0])
def test_rigid_rotation_of_the_whole_system_produces_no_force(tilt_free):
    p = load_params({"fruit_tilt_free": tilt_free})
    sysm = build(p, "default")
    st = initial_state(sysm)
    q = expm(np.array([0.9, -2.0, 1.4]))            # a large rigid rotation about a point
    pivot = np.array([3.0, -1.0, 5.0])
    st.x = pivot + (st.x - pivot) @ q.T
    st.r = q[None] @ st.r
    st.x[sysm.layer.node_stalk] = pivot + (sysm.x0[sysm.layer.node_stalk] - pivot) @ q.T
    f, _, out = assemble(sysm, st, st, 1e-3, tangent=False)
    stiffest = max(g.c_gamma.max() for g in sysm.groups)     # the rigid fruit link when present
    assert np.abs(f).max() < 1e-14 * stiffest * 100          # round-off of ~100 mm coordinates
    assert np.abs(out["layer"][0]).max() < 1e-12          # no opening of the layer either


def _deformed_coarse_system(seed):
    """The coarse system and a state moved off its reference by random (seeded) displacements
    of ~0.05 mm and rotations of ~0.05 rad at every node."""
    sysm = build(load_params(), "coarse")
    st = initial_state(sysm)
    rng = np.random.default_rng(seed)
    st.x = st.x + 0.05 * rng.normal(size=st.x.shape)
    st.r = expm(0.05 * rng.normal(size=(len(st.x), 3))) @ st.r
    return sysm, st


def test_rigid_rotation_rotates_the_forces_of_a_deformed_system():
    sysm, st = _deformed_coarse_system(3)
    f1, _, _ = assemble(sysm, st, st, 1e-3, tangent=False)
    q = expm(np.array([-0.4, 1.3, 2.2]))
    st2 = st.copy()
    st2.x = st.x @ q.T
    st2.r = q[None] @ st.r
    f2, _, _ = assemble(sysm, st2, st, 1e-3, tangent=False)
    assert np.allclose(f2.reshape(-1, 3), f1.reshape(-1, 3) @ q.T, atol=1e-9)


def test_tangent_is_the_derivative_of_the_internal_forces():
    sysm, st = _deformed_coarse_system(0)
    st.x[sysm.layer.node_stalk] += [0.003, 0.002, 0.012]     # layer opened into softening
    f, k, out = assemble(sysm, st, st, 1e-3)
    assert out["layer"][3].max() > 0.5
    h = 1e-6
    kfd = np.zeros_like(k)
    for j in range(sysm.ndof):
        inc = np.zeros(sysm.ndof)
        inc[j] = h
        sp, sm = st.copy(), st.copy()
        for s_, sign in ((sp, 1), (sm, -1)):
            d = (sign * inc).reshape(-1, 6)
            s_.x += d[:, :3]
            s_.r = expm(d[:, 3:]) @ s_.r
        kfd[:, j] = (assemble(sysm, sp, st, 1e-3, False)[0] - assemble(sysm, sm, st, 1e-3, False)[0]) / (2 * h)
    assert np.abs(k - kfd).max() < 1e-7 * np.abs(k).max()


def test_strain_variation_matches_complex_step_of_the_strains():
    rng = np.random.default_rng(1)
    n = 4
    frame = np.broadcast_to(np.eye(3), (n, 3, 3))
    length = np.full(n, 2.0)
    x1 = rng.normal(size=(n, 3))
    x2 = x1 + np.array([0.1, 0.2, 2.0]) + 0.1 * rng.normal(size=(n, 3))
    r1 = expm(rng.normal(size=(n, 3)))
    r2 = r1 @ expm(0.3 * rng.normal(size=(n, 3)))
    _, _, aux = beam.strains(x1, x2, r1, r2, frame, length)
    b = beam.bmatrix(aux, length)
    bcs = np.zeros((n, 6, 12))
    for j in range(12):
        e = np.zeros(3)
        e[j % 3] = 1
        a1, a2, q1, q2 = x1.astype(complex), x2.astype(complex), r1.astype(complex), r2.astype(complex)
        if j < 3:
            a1 = a1 + 1j * H_CS * e
        elif j < 6:
            q1 = (np.eye(3) + 1j * H_CS * skew(e)) @ q1
        elif j < 9:
            a2 = a2 + 1j * H_CS * e
        else:
            q2 = (np.eye(3) + 1j * H_CS * skew(e)) @ q2
        g, kap, _ = beam.strains(a1, a2, q1, q2, frame, length)
        bcs[:, :3, j], bcs[:, 3:, j] = g.imag / H_CS, kap.imag / H_CS
    assert np.abs(b - bcs).max() < 1e-12


def test_fibre_section_hardens_to_the_failure_stress_and_no_further():
    grp = beam.BeamGroup(nodes=np.zeros((1, 2), int), frame=np.eye(3)[None], length_mm=np.ones(1),
                         c_gamma=np.zeros(3), c_kappa=np.zeros(3), fibre_y_mm=np.zeros((1, 2)),
                         fibre_w_mm2=np.ones(1), modulus_MPa=141.37, yield_MPa=3.14, hardening_MPa=24.2,
                         failure_MPa=5.56)
    eps = np.array([[0.01, 0.03, 0.2, -0.2]]).T
    sig, ep, _ = beam.fibre_stress(grp, eps, np.zeros((4, 1)), np.zeros((4, 1)))
    e_t = 141.37 * 24.2 / (141.37 + 24.2)
    assert sig[0, 0] == pytest.approx(141.37 * 0.01) and ep[0, 0] == 0        # elastic below yield
    assert sig[1, 0] == pytest.approx(3.14 + e_t * (0.03 - 3.14 / 141.37))   # hardening
    assert sig[2, 0] == pytest.approx(5.56) and sig[3, 0] == pytest.approx(-5.56)  # capped
