"""The grip_slip effect (solver/effects/grip_slip.py): a chuck that holds the fruit by friction
passes at most T_s about its twist axis, slips beyond it, and stays rigid across it; at an oblique
grip that lets the layer take the turn and the time the lab's 60 deg pull-and-twist test shows."""
import numpy as np
import pytest

from solver import LoadCase, load_params, simulate
from solver.effects.grip_slip import SlipJoint, _rodrigues

AXIS = np.array([0.0, np.sin(1.0), -np.cos(1.0)])   # an oblique twist axis
K_ROT, T_S = 1.0e4, 50.0


def _joint_forces(fruit_rotation, slip_old=0.0, tangent=False):
    joint = SlipJoint("grip_slip", 0, 1, AXIS, 1.0e4, K_ROT, T_S)
    x = np.zeros((2, 3))
    r = np.stack([np.eye(3), fruit_rotation])
    f, k = np.zeros(12), np.zeros((12, 12))
    out = joint.evaluate(x, r, {"slip": np.array([slip_old])}, 0.01, tangent, f, k)
    return joint, f, k, out


def test_the_grip_passes_the_elastic_moment_below_the_friction_torque_and_does_not_slip():
    joint, f, _, out = _joint_forces(_rodrigues(AXIS, 0.002))          # k phi = 20 < T_s
    assert f[9:12] == pytest.approx(K_ROT * 0.002 * AXIS, rel=1e-5)    # moment about the axis on the fruit
    assert f[3:6] == pytest.approx(-f[9:12])                           # and its reaction on the chuck
    assert out.slip_rad == 0.0


def test_beyond_the_friction_torque_the_fruit_slips_and_the_moment_stays_at_it():
    joint, f, _, out = _joint_forces(_rodrigues(AXIS, 0.5))            # k phi = 5000 >> T_s
    assert f[9:12] == pytest.approx(T_S * AXIS, rel=1e-6)
    assert out.slip_rad == pytest.approx(0.5 - T_S / K_ROT, rel=1e-6)
    assert joint.dissipation(None, out, {"slip": np.zeros(1)})["friction"] == pytest.approx(T_S * out.slip_rad)
    # from the slipped state the same turn is elastic again: the moment is what is left of it
    _, f2, _, out2 = _joint_forces(_rodrigues(AXIS, 0.5), slip_old=out.slip_rad)
    assert f2[9:12] == pytest.approx(T_S * AXIS, rel=1e-6) and out2.slip_rad == pytest.approx(out.slip_rad)


def test_across_the_twist_axis_the_grip_stays_rigid():
    across = np.cross(AXIS, [1.0, 0.0, 0.0])
    across /= np.linalg.norm(across)
    _, f, _, out = _joint_forces(_rodrigues(across, 0.01))
    assert f[9:12] @ across == pytest.approx(K_ROT * 0.01, rel=1e-3)   # a rigid penalty, no slip
    assert out.slip_rad == 0.0


def test_the_joint_tangent_is_the_derivative_of_its_forces():
    rot = _rodrigues(AXIS, 0.001) @ _rodrigues(np.array([1.0, 0.0, 0.0]), 0.002)
    _, f0, k, _ = _joint_forces(rot, tangent=True)
    h = 1e-7
    for j in (9, 10, 11):                      # the fruit's rotation columns (spatial increments)
        dv = np.zeros(3)
        dv[j - 9] = h
        rot_h = _rodrigues(dv / h, h) @ rot
        _, fh, _, _ = _joint_forces(rot_h)
        assert k[:, j] == pytest.approx((fh - f0) / h, rel=1e-4, abs=1e-3)


@pytest.fixture(scope="module")
def chuck_60():
    case, held = LoadCase(60, 3, 2.115), {"fruit_tilt_free": 0}
    return simulate(case, load_params(held), "coarse"), simulate(case, load_params({**held, "grip_slip_torque_Nmm": 100}), "coarse")


def test_a_slipping_chuck_lets_the_layer_take_two_radians_of_turn_at_60_deg(chuck_60):
    rigid, slipping = chuck_60
    assert rigid.status == slipping.status == "ok"
    assert rigid.time_s * 2.115 < 0.3                        # rigid: it drags the stalk's end round 31 mm
    assert slipping.time_s * 2.115 > 2.0                     # slipping: over 2 rad of the chuck's turn
    assert slipping.force_N > 2 * rigid.force_N              # and the pull builds the force meanwhile
    e = slipping.energies_Nmm
    assert e["friction"] > 0.5 * e["external"]               # most of the work goes into the slip
    assert abs(slipping.info["energy_balance_error_Nmm"]) < 0.01 * e["external"]


def test_a_pure_pull_does_not_load_the_slip_joint():
    case = LoadCase(60, 3, 0)
    held = {"fruit_tilt_free": 0}
    base = simulate(case, load_params(held), "coarse")
    slip = simulate(case, load_params({**held, "grip_slip_torque_Nmm": 20}), "coarse")
    assert slip.force_N == pytest.approx(base.force_N, rel=2e-3)
    assert slip.time_s == pytest.approx(base.time_s, rel=2e-3)
    assert slip.energies_Nmm["friction"] < 1e-3 * slip.energies_Nmm["external"]
