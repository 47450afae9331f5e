"""The extension point of issue 12: a physics effect is one module with ``NAME`` and
``apply(sysm, p) -> System``; it may add an element group that brings its own energy entries.

The example effect here (a test double, not a model feature) ties the branch node at the joint to
the ground with a linear spring and dashpot (Kelvin-Voigt), written in plain numpy: its stored energy
joins the ledger's "elastic", its dissipation a new entry "dashpot", and the run still balances.
"""
from typing import NamedTuple

import numpy as np
import pytest

import solver.effects
from solver import LoadCase, load_params, simulate
from solver.elements import ElementGroup
from solver.structure import build


class SpringOutput(NamedTuple):
    u: np.ndarray        # (3,) mm, displacement of the node
    force: np.ndarray    # (3,) N, spring + dashpot force on the node


class GroundSpring(ElementGroup):
    """A spring (N/mm) and dashpot (N s/mm) from a node's translation to its reference position."""

    def __init__(self, node, x0, stiffness_N_mm, damping_Ns_mm):
        self.name, self.node, self.x0 = "ground_spring", node, np.array(x0, float)
        self.k, self.c = stiffness_N_mm, damping_Ns_mm
        self.dofs = np.array([6 * node + np.arange(3)])

    def initial_history(self):
        return {"u": np.zeros(3)}

    def evaluate(self, x, r, history, dt_s, tangent, f, k):
        u = x[self.node] - self.x0
        force = self.k * u + self.c * (u - history["u"]) / dt_s
        d = self.dofs[0]
        f[d] += force
        if tangent:
            k[d, d] += self.k + self.c / dt_s
        return SpringOutput(u, force)

    def accepted(self, out):
        return {"u": out.u}

    def stored_energy(self, out):
        return 0.5 * self.k * float(out.u @ out.u)

    def dissipation(self, out_old, out_new, history_old):
        work = 0.5 * float((out_old.force + out_new.force) @ (out_new.u - out_old.u))
        return {"dashpot": work - (self.stored_energy(out_new) - self.stored_energy(out_old))}


def spring_effect(stiffness, damping):
    def apply(sysm, p, case=None):
        node = sysm.layer.node_branch            # the branch at the joint, held back by the support
        return sysm.with_elements(GroundSpring(node, sysm.x0[node], stiffness, damping))
    return apply


@pytest.fixture
def with_effect(monkeypatch):
    def install(effect):
        monkeypatch.setattr(solver.effects, "registered", lambda: [effect])
    return install


def test_at_default_parameters_the_registered_effects_add_nothing_to_the_system():
    assert solver.effects.registered()          # the effects of issue 13 (tests/test_solver_effects_registry.py)
    sysm = build(load_params(), "coarse")
    assert [g.name for g in sysm.elements] == ["branch", "stalk", "link", "layer"]
    assert sysm.drive_node is None and not sysm.settle


def test_an_effect_that_adds_nothing_leaves_the_answers_bit_identical(with_effect):
    case = LoadCase(45, 5, 1.57)
    base = simulate(case, load_params(), "coarse")
    with_effect(spring_effect(0.0, 0.0))
    same = simulate(case, load_params(), "coarse")
    assert same.force_N == base.force_N and same.time_s == base.time_s
    assert same.energies_Nmm["elastic"] == base.energies_Nmm["elastic"]
    assert same.energies_Nmm["dashpot"] == 0.0


def test_an_effects_element_group_changes_the_answer_and_its_energy_enters_the_balance(with_effect):
    case = LoadCase(0, 5, 0)
    base = simulate(case, load_params(), "coarse")
    with_effect(spring_effect(2.0, 0.5))
    res = simulate(case, load_params(), "coarse")
    assert res.status == "ok"
    assert res.force_N != base.force_N
    e = res.energies_Nmm
    assert e["dashpot"] > 0
    dissipated = e["plastic"] + e["dissipated"] + e["viscous"] + e["dashpot"]
    assert e["elastic"] + dissipated == pytest.approx(e["external"], rel=0.01)
    assert abs(res.info["energy_balance_error_Nmm"]) < 0.01 * e["external"]
