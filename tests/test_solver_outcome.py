"""Outcome of a pick (solver/README.md): a stalk weaker than the layer breaks, a stronger one
detaches, and nothing separates without an outcome of no_separation."""
import numpy as np
import pytest

from solver import load_params, simulate
from solver.interface import LoadCase
from solver.outcome import stalk_section_failed

PULL = LoadCase(0.0, 5.0, 0.0)


def test_a_section_fails_only_when_every_fibre_is_at_the_failure_stress():
    sigma = np.array([[5.56, 5.56, -5.56], [5.56, 5.0, 5.56]])
    assert stalk_section_failed(sigma, 5.56)                     # element 0: all fibres at the cap
    assert not stalk_section_failed(sigma[1:], 5.56)            # one fibre below: not yet
    assert not stalk_section_failed(None, 5.56)                 # an elastic stalk never fails


def test_a_stalk_weaker_than_the_layer_breaks_at_once_under_a_pure_pull():
    # The case: it used to run 7 minutes and end "failed: step limit".
    p = load_params({"stalk_yield_stress_MPa": 1.0, "stalk_failure_stress_MPa": 1.5})
    res = simulate(PULL, p, "coarse")
    assert (res.status, res.outcome) == ("ok", "stalk_broken")
    area = np.pi * p.stalk_diameter_mm ** 2 / 4
    assert res.force_N == pytest.approx(1.5 * area, rel=0.03)   # the section's tensile capacity
    assert res.force_N < p.layer_normal_strength_MPa * area      # below what the layer would carry
    assert res.info["steps"] < 200 and res.info["max_damage"] < 0.5


def test_the_default_stalk_is_stronger_than_the_layer_and_the_fruit_detaches():
    p = load_params()
    res = simulate(PULL, p, "coarse")
    assert (res.status, res.outcome) == ("ok", "detached")
    assert res.info["stalk_broken"] is False


def test_a_stalk_just_stronger_than_the_layer_still_detaches():
    # failure stress 10% above the layer's normal strength: the layer gives way first
    p = load_params({"stalk_yield_stress_MPa": 3.0, "stalk_failure_stress_MPa": 1.1 * 4.283})
    res = simulate(PULL, p, "coarse")
    assert (res.status, res.outcome) == ("ok", "detached")


def test_no_outcome_but_no_separation_when_nothing_separates():
    res = simulate(PULL, load_params({"t_max_s": 0.2}), "coarse")
    assert (res.status, res.outcome) == ("no_separation", "no_separation")
    assert res.force_N is None


def test_an_unloaded_run_has_no_outcome():
    res = simulate(LoadCase(0.0, 0.0, 0.0), load_params(), "coarse")
    assert (res.status, res.outcome) == ("no_load", "")


@pytest.mark.parametrize("override", [{"penalty_alpha": 1e-300}, {"stalk_elastic_modulus_MPa": 1e-300}])
def test_a_run_whose_solution_is_not_finite_fails_instead_of_passing_for_no_separation(override):
    res = simulate(LoadCase(60, 5, 1), load_params(override), "coarse")
    assert res.status == "failed" and not res.outcome and res.force_N is None
    assert res.reason.startswith("the solution is not finite (energies_Nmm.dissipated")
