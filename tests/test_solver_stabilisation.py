"""Viscous stabilisation (solver.stabilisation): the dampers' forces, tangent and dissipation, and
the solver's fallback through the torsional instability of thin branches at 0 deg with twist."""
import json
from pathlib import Path

import numpy as np
import pytest

import solver.model as model
from solver import LoadCase, load_params, simulate
from solver.rotations import expm
from solver.stabilisation import ViscousStabiliser

APPLES = json.loads((Path(__file__).parent / "data" / "thin_branch_apples.json").read_text())
# designs/retention.csv row 8, sample 147: a 2.5 mm branch whose Newton solve fails at every step
# size from t = 0.211 s at default fidelity
THIN_BRANCH = APPLES["row8_sample147"]["params"]
FOLDING = LoadCase(angle_deg=0.0, pull_mm_s=2.5, twist_rad_s=3.14)
# row 7, sample 5: at 10 deg instead of its 0 its stabilised path depends on the dampers (14.4 N with
# them, 16.4 N with dampers 10x weaker)
THIN_BRANCH_2 = APPLES["row7_sample5"]["params"]
PATH_DEPENDENT = LoadCase(angle_deg=10.0, pull_mm_s=2.5, twist_rad_s=0.785)

C_N_S_MM, LENGTH_MM, DT_S = 0.02, 1.5, 1e-3


def _nodes(n=3, seed=0):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, 3)) * 10
    r = np.stack([expm(rng.normal(size=3)) for _ in range(n)])
    return x, r


def _evaluate(grp, x, r, history, tangent=False):
    ndof = 6 * x.shape[0]
    f, k = np.zeros(ndof), np.zeros((ndof, ndof))
    out = grp.evaluate(x, r, history, DT_S, tangent, f, k)
    return f, k, out


def test_a_damper_resists_with_c_times_the_steps_velocity():
    x0, r0 = _nodes()
    grp = ViscousStabiliser([0, 2], C_N_S_MM, LENGTH_MM, x0, r0)
    dx, phi = np.array([0.01, -0.02, 0.005]), np.array([1e-3, 2e-3, -5e-4])
    x, r = x0.copy(), r0.copy()
    x[2] += dx
    r[2] = expm(phi) @ r0[2]
    f, _, out = _evaluate(grp, x, r, grp.initial_history())
    np.testing.assert_allclose(f[12:15], C_N_S_MM * dx / DT_S, rtol=1e-12)
    np.testing.assert_allclose(f[15:18], C_N_S_MM * LENGTH_MM ** 2 * phi / DT_S, rtol=1e-9)
    assert not f[:12].any()   # node 0 did not move; node 1 has no damper


def test_the_dampers_tangent_is_the_derivative_of_their_force():
    x0, r0 = _nodes()
    grp = ViscousStabiliser([0, 1, 2], C_N_S_MM, LENGTH_MM, x0, r0)
    x, r = x0 + 1e-3, np.stack([expm(np.array([1e-4, 0, 2e-4])) @ q for q in r0])
    f, k, _ = _evaluate(grp, x, r, grp.initial_history(), tangent=True)
    eps = 1e-7
    for dof in range(18):
        xp, rp = x.copy(), r.copy()
        node, i = divmod(dof, 6)
        if i < 3:
            xp[node, i] += eps
        else:   # a spatial spin, as the solver perturbs rotations
            rp[node] = expm(eps * np.eye(3)[i - 3]) @ r[node]
        fp, _, _ = _evaluate(grp, xp, rp, grp.initial_history())
        # exact for translations; for spins up to terms of the order of the step's rotation
        # (|phi| = 2.2e-4 rad: the log map's Jacobian is I + [phi]/2 + ...)
        np.testing.assert_allclose((fp - f) / eps, k[:, dof], rtol=1e-6, atol=2.5e-4 * k[dof, dof])


def test_the_dampers_dissipate_their_force_times_the_increment_and_never_give_energy_back():
    x0, r0 = _nodes()
    grp = ViscousStabiliser([0, 1, 2], C_N_S_MM, LENGTH_MM, x0, r0)
    x = x0 + np.array([0.1, -0.2, 0.05])
    f, _, out = _evaluate(grp, x, r0, grp.initial_history())
    work = grp.dissipation(None, out, grp.initial_history())["stabilisation"]
    assert work == pytest.approx(sum(float(f[6 * n:6 * n + 3] @ (x[n] - x0[n])) for n in range(3)), rel=1e-12)
    assert work > 0
    history = grp.accepted(out)   # the next step starts where this one ended
    _, _, still = _evaluate(grp, x, r0, history)
    assert grp.dissipation(out, still, history)["stabilisation"] == 0.0


def test_the_dampers_carry_a_thin_branch_through_its_fold_whatever_their_strength():
    p = load_params(THIN_BRANCH)
    res = model._run(FOLDING, p, "default")
    weaker = model._run(FOLDING, p, "default", model.STABILISATION_FORCE_SHARE / 10)
    for r in (res, weaker):
        assert r.status == "ok" and r.outcome == "detached"
        assert r.info["stabilised_from_s"] == pytest.approx(0.2114, abs=1e-3)
        assert r.info["stabilisation_episodes"] == 1
        e = r.energies_Nmm
        assert 0 < e["stabilisation"] < 0.25 * e["external"]   # the snap's energy release (15%)
        assert abs(r.info["energy_balance_error_Nmm"]) < 0.01 * e["external"]
    assert res.force_N == pytest.approx(weaker.force_N, rel=model.STABILISATION_AGREEMENT)
    assert res.time_s == pytest.approx(weaker.time_s, rel=model.STABILISATION_AGREEMENT)


def test_a_fold_only_the_default_mesh_has_fails_the_run_naming_the_mesh():
    # coarse and fine pass t = 0.2114 s without an instability and agree (4.57 and 4.61 N) where
    # the stabilised default run gives 13.1 N: the stabilised path is the default mesh's
    res = simulate(FOLDING, load_params(THIN_BRANCH))
    assert res.status == "failed" and res.force_N is None
    assert "t = 0.2114 s" in res.reason
    assert "at fidelity fine the run passes that point without an instability" in res.reason
    assert "it is the default mesh's" in res.reason


def test_a_result_the_dampers_decide_is_not_confirmed():
    p = load_params(THIN_BRANCH_2)
    res = model._run(PATH_DEPENDENT, p, "default")
    weaker = model._run(PATH_DEPENDENT, p, "default", model.STABILISATION_FORCE_SHARE / 10)
    assert res.status == weaker.status == "ok"
    assert abs(res.force_N / weaker.force_N - 1) > 0.1    # 14.4 N against 16.4 N
    confirmed = model._confirmed(res, weaker, "fine", res)   # (a neighbour that met the same instability)
    assert confirmed.status == "failed"
    assert "force_N is 14.37 with the dampers and 16.38 with dampers 10x weaker" in confirmed.reason


@pytest.mark.slow
def test_a_snap_every_mesh_meets_is_passed_and_rsm_solve_says_so(rsm_cli, tmp_path):
    # far beyond picking speeds (1000 rad/s of twist alone at 75 deg, where the layer's damage
    # viscosity no longer regularises its snap-back) the run meets an instability just after the
    # peak at every fidelity at the same time (coarse 5.21 N, default 5.17, fine 5.17)
    out = tmp_path / "snap.json"
    res = rsm_cli("solve", "--angle-deg", 75, "--pull-mm-s", 0, "--twist-rad-s", 1000, "--fidelity", "coarse",
                  "--json", out)
    assert res.returncode == 0, res.stderr
    assert "passed an instability at t = 0.001099 s with viscous stabilisation (the neighbouring fidelity meets it at 0.001111 s)" in res.stdout
    info = json.loads(out.read_text())["info"]
    assert info["stabilisation_onset_at_neighbour_s"] == pytest.approx(info["stabilised_from_s"], rel=0.05)
    assert info["stabilisation_agreement"] < model.STABILISATION_AGREEMENT
