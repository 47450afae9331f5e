"""The compiled kernels (solver.kernels) compute what the numpy reference modules compute.

beam.py, layer.py and cohesive.py stay the readable statement of the mathematics; the
assembly runs the compiled per-element forms. At deformed, plastic and damaged states both
give the same forces, strains, fibre states, tractions and damage to round-off, and the
compiled tangent is the complex-step tangent of the numpy forms.
"""
import numpy as np
import pytest

from solver import beam, kernels, layer as layer_mod, load_params
from solver.rotations import expm, logm
from solver.structure import H_CS, _element_inputs, _full_tangent, assemble, build, initial_state


def _deformed(fidelity="coarse", seed=0, opening=(0.003, 0.002, 0.012), tilt=1.0):
    p = load_params({"fruit_tilt_free": tilt})
    sysm = build(p, fidelity)
    st = initial_state(sysm)
    rng = np.random.default_rng(seed)
    st.x = st.x + 0.05 * rng.normal(size=st.x.shape)
    st.r = expm(0.05 * rng.normal(size=(len(st.x), 3))) @ st.r
    st.x[sysm.layer.node_stalk] += opening
    return sysm, st


def _numpy_assembly(sysm, st, com, dt):
    """The pre-kernel assembly: batched numpy complex-step forms of beam.py and layer.py."""
    ndof = sysm.ndof
    f, k = np.zeros(ndof), np.zeros((ndof, ndof))
    outs = {}
    for grp_el in sysm.elements:
        name = grp_el.name
        if name == "layer":
            lay = sysm.layer
            j, t = lay.node_branch, lay.node_stalk
            xj, xt, rj, rt = (a[0] for a in _element_inputs(st.x[[j]], st.r[[j]], st.x[[t]], st.r[[t]], True))
            h = com.history[name]
            fl, g, tr, d, dv, extra = layer_mod.internal_force(lay, xj, rj, xt, rt, h["d"][None], h["dv"][None], dt)
            k2 = (np.imag(fl[1:]) / H_CS).T[None]
            kl = _full_tangent(k2, np.real(fl[0])[None], st.x[[j]], st.x[[t]])[0]
            dofs = grp_el.dofs[0]
            k[np.ix_(dofs, dofs)] += kl
            f[dofs] += np.real(fl[0])
            outs[name] = (np.real(g[0]), np.real(tr[0]), np.real(d[0]), np.real(dv[0]))
            continue
        grp = grp_el.group
        n1, n2 = grp.nodes[:, 0], grp.nodes[:, 1]
        xi = _element_inputs(st.x[n1], st.r[n1], st.x[n2], st.r[n2], True)
        state = (com.history[name]["ep"], com.history[name]["alpha"]) if grp.plastic else None
        fe, _, strain, fib = beam.internal_force(grp, *xi, state)
        f0 = np.real(fe[:, 0])
        ke = _full_tangent(np.swapaxes(np.imag(fe[:, 1:]) / H_CS, 1, 2), f0, st.x[n1], st.x[n2])
        np.add.at(f, grp_el.dofs, f0)
        np.add.at(k, (grp_el.dofs[:, :, None], grp_el.dofs[:, None, :]), ke)
        outs[name] = (np.real(strain[0][:, 0]), np.real(strain[1][:, 0])) + \
            (() if fib is None else tuple(np.real(a[:, 0]) for a in fib))
    return f, k, outs


@pytest.mark.parametrize("tilt", [0.0, 1.0])
@pytest.mark.parametrize("opening", [(0.0, 0.0, 0.002), (0.003, 0.002, 0.012), (0.02, -0.01, -0.004)])
def test_compiled_assembly_equals_the_numpy_forms_to_round_off(opening, tilt):
    sysm, st = _deformed(opening=opening, tilt=tilt)
    com = st.copy()
    stalk = com.history["stalk"]
    rng = np.random.default_rng(5)
    stalk["ep"][:] = 0.01 * rng.normal(size=stalk["ep"].shape)     # plastic history to unload from
    stalk["alpha"][:] = np.abs(stalk["ep"])
    com.history["layer"]["d"][:] = com.history["layer"]["dv"][:] = 0.3 * rng.random(sysm.layer.w_mm2.size)
    f, k, out = assemble(sysm, st, com, 1e-3)
    f_np, k_np, out_np = _numpy_assembly(sysm, st, com, 1e-3)
    assert np.abs(f - f_np).max() <= 1e-11 * np.abs(f_np).max()
    assert np.abs(k - k_np).max() <= 1e-11 * np.abs(k_np).max()
    lay = out["layer"]
    for ours, ref in zip((lay.g, lay.traction, lay.d, lay.dv), out_np["layer"]):
        assert np.allclose(ours, ref, rtol=1e-12, atol=1e-14)
    st_out = out["stalk"]
    for ours, ref in zip((st_out.gamma, st_out.kappa, st_out.sigma, st_out.ep, st_out.alpha), out_np["stalk"]):
        assert np.allclose(ours, ref, rtol=1e-12, atol=1e-14)
    assert (st_out.ep != com.history["stalk"]["ep"]).any()       # the state really is plastic


def test_residual_only_assembly_gives_the_same_forces_as_with_the_tangent():
    sysm, st = _deformed()
    f1, k1, _ = assemble(sysm, st, st, 1e-3, tangent=True)
    f2, k2, _ = assemble(sysm, st, st, 1e-3, tangent=False)
    assert k2 is None and np.array_equal(f1, f2)


def test_compiled_rotation_updates_equal_the_numpy_maps():
    rng = np.random.default_rng(2)
    x, r = rng.normal(size=(5, 3)), expm(rng.normal(size=(5, 3)))
    inc = np.concatenate([rng.normal(size=(5, 3)), np.array([[0, 0, 0], [1e-3, 0, 0], [0.5, -1, 0.3], [2, 1, -0.5], [0, 3, 0]])], 1)
    x2, r2 = x.copy(), r.copy()
    kernels.apply_increment(x2, r2, inc)
    assert np.allclose(x2, x + inc[:, :3], rtol=0, atol=1e-15)
    assert np.allclose(r2, expm(inc[:, 3:]) @ r, rtol=0, atol=1e-14)
    out = np.empty((5, 6))
    kernels.increment(x, r, x2, r2, out)
    assert np.allclose(out[:, 3:], logm(r2 @ np.swapaxes(r, 1, 2)), rtol=0, atol=1e-13)


def test_band_lu_solves_like_a_dense_solve():
    rng = np.random.default_rng(4)
    n, kl, ku = 40, 5, 3
    a = np.zeros((n, n))
    for i in range(n):
        for j in range(max(0, i - kl), min(n, i + ku + 1)):
            a[i, j] = rng.normal()
    b = rng.normal(size=n)
    lu, piv = a.copy(), np.zeros(n, np.int64)
    assert kernels.band_lu(lu, kl, ku, piv)
    x = b.copy()
    kernels.band_solve(lu, kl, ku, piv, x)
    assert np.allclose(x, np.linalg.solve(a, b), rtol=1e-10, atol=1e-12)
    assert not kernels.band_lu(np.zeros((3, 3)), 1, 1, np.zeros(3, np.int64))   # a zero pivot is refused


# grip slip: the chuck's slip joint; fruit mass: the fruit's weight as a dead load; both are
# compiled extras inside the fused solve
GRIP_SLIP = {"fruit_tilt_free": 0.0, "grip_slip_torque_Nmm": 100.0}
FRUIT_WEIGHT = {"fruit_tilt_free": 1.0, "fruit_mass_kg": 0.29}


@pytest.mark.parametrize("case, overrides, fidelity", [
    ((60.0, 5.0, 0.0), {"fruit_tilt_free": 1.0}, "coarse"), ((45.0, 5.0, 1.57), {"fruit_tilt_free": 1.0}, "coarse"),
    ((90.0, 5.0, 1.57), {"fruit_tilt_free": 0.0}, "coarse"), ((60.0, 3.0, 2.115), GRIP_SLIP, "coarse"),
    ((60.0, 3.0, 2.115), FRUIT_WEIGHT, "coarse"), ((60.0, 3.0, 2.115), {**GRIP_SLIP, "fruit_mass_kg": 0.29}, "coarse")])
def test_the_compiled_newton_solve_gives_the_python_loops_numbers_bit_for_bit(case, overrides, fidelity, monkeypatch):
    from solver import LoadCase, simulate
    from solver import model
    p = load_params(overrides)
    fused = simulate(LoadCase(*case), p, fidelity)
    monkeypatch.setattr(model, "USE_FUSED", False)
    python = simulate(LoadCase(*case), p, fidelity)
    assert fused.status == python.status == "ok"
    assert (fused.force_N, fused.time_s, fused.energies_Nmm) == (python.force_N, python.time_s, python.energies_Nmm)
    assert fused.force_history_N == python.force_history_N and fused.torque_history_Nmm == python.torque_history_Nmm
    drop = ("wall_s",)
    assert {k: v for k, v in fused.info.items() if k not in drop} == {k: v for k, v in python.info.items() if k not in drop}


@pytest.mark.parametrize("overrides", [GRIP_SLIP, FRUIT_WEIGHT])
def test_a_slip_joint_or_a_dead_load_keeps_the_solve_compiled(overrides):
    from solver import LoadCase, elements
    from solver.effects import grip_slip
    assert grip_slip._EXTRA_SLIP_JOINT == kernels.EXTRA_SLIP_JOINT   # the effect's copy of the kernel's code
    sysm = build(load_params(overrides), "coarse", case=LoadCase(60.0, 3.0, 2.115))
    assert any(elements.is_compiled_extra(g) for g in sysm.elements)
    assert elements.fuse(sysm.elements) is not None
