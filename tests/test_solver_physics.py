"""Verification 3-5: section benchmarks, energy balance, step and mesh convergence."""
import math

import numpy as np
import pytest

from solver import LoadCase, load_params, simulate
from solver.section import disk_quadrature

ELASTIC_STALK = {"stalk_yield_stress_MPa": 1000.0, "stalk_failure_stress_MPa": 1000.0}


def _radius():
    return 0.5 * load_params().stalk_diameter_mm


def test_section_area_and_polar_moment_converge_at_fourth_order_in_the_mesh_size():
    # quadratic isoparametric triangles: the boundary is exact to h^3 per edge, so the disk's area
    # and its polar moment (what sets the axial and the torsional response) err by O(h^4); each
    # refinement halves h
    radius = 1.35
    errors = []
    for refine in range(4):
        q = disk_quadrature(radius, refine)
        polar = float(q.w_mm2 @ (q.y_mm ** 2).sum(axis=1))
        errors.append((abs(q.area_mm2 / (math.pi * radius ** 2) - 1),
                       abs(polar / (math.pi * radius ** 4 / 2) - 1)))
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((rates > 3.8) & (rates < 4.2)), rates
    assert max(errors[1]) < 3e-3   # refine=1, the default and fine fidelities' section


def test_pure_axial_pull_peaks_at_normal_strength_times_area():
    p = load_params(ELASTIC_STALK)
    res = simulate(LoadCase(0, 5, 0), p, "default")
    assert res.status == "ok"
    target = p.layer_normal_strength_MPa * math.pi * _radius() ** 2
    assert res.force_N == pytest.approx(target, rel=0.02)
    assert res.info["max_plastic_strain"] == 0.0


def test_pure_torsion_peak_lies_between_first_yield_and_fully_developed_shear():
    p = load_params(ELASTIC_STALK)
    res = simulate(LoadCase(0, 0, 1.0), p, "default")
    assert res.status == "ok"
    r, tau = _radius(), p.layer_shear_strength_MPa
    first = tau * (math.pi * r ** 4 / 2) / r
    full = 2 * math.pi / 3 * r ** 3 * tau
    assert first <= res.info["peak_torque_Nmm"] <= full
    assert res.force_N < 0.01 * tau * math.pi * r ** 2      # torsion alone transmits no force


@pytest.mark.parametrize("case", [(0, 5, 0), (60, 5, 0), (0, 0, 1.57), (45, 5, 1.57)])
def test_external_work_balances_stored_and_dissipated_energy(case):
    res = simulate(LoadCase(*case), load_params(), "default")
    assert res.status == "ok"
    e = res.energies_Nmm
    assert e["external"] > 0 and e["dissipated"] > 0 and e["plastic"] >= 0 and e["viscous"] >= -1e-6 * e["external"]
    stored = e["elastic"] + e["plastic"] + e["dissipated"] + e["viscous"]
    assert stored == pytest.approx(e["external"], rel=0.01)


def test_layer_dissipates_its_fracture_energy_in_pure_pull():
    p = load_params()
    res = simulate(LoadCase(0, 5, 0), p, "default")
    area = math.pi * _radius() ** 2
    assert res.energies_Nmm["dissipated"] == pytest.approx(p.layer_mode1_energy_N_mm * area, rel=0.01)


def _rel(a, b):
    return abs(a - b) / abs(b)


@pytest.mark.slow
@pytest.mark.parametrize("angle", [0, 60, 90])
def test_halving_the_step_and_refining_change_the_responses_by_at_most_3_percent(angle):
    case = LoadCase(angle, 5, 0)
    ref = simulate(case, load_params(), "default")
    half = simulate(case, load_params({"step_scale": 0.5}), "default")
    fine = simulate(case, load_params(), "fine")
    for other in (half, fine):
        assert other.status == ref.status == "ok"
        assert _rel(other.force_N, ref.force_N) <= 0.03
        assert _rel(other.time_s, ref.time_s) <= 0.03


@pytest.mark.slow
def test_responses_converge_as_the_viscosity_goes_to_zero():
    case = LoadCase(0, 5, 0)
    runs = [simulate(case, load_params({"viscosity_s": eta}), "coarse") for eta in (1e-3, 1e-4, 1e-5)]
    assert all(r.status == "ok" for r in runs)
    forces = [r.force_N for r in runs]
    times = [r.time_s for r in runs]
    # each decade of eta shrinks the change of both responses at least threefold (about linear in eta)
    for values in (forces, times):
        assert abs(values[2] - values[1]) < abs(values[1] - values[0]) / 3
        assert _rel(values[2], values[1]) < 0.01
    # viscosity only delays damage: the peak falls towards the rate-independent strength
    assert forces[2] < forces[1] < forces[0]
