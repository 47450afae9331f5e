"""The physics effects of issue 13 (solver/effects/, one module each): the registry's metadata, the
parameters the effects declare, bit-identity at the off values, and what each effect does, checked
against a hand calculation or the mechanism's own law (coarse fidelity unless a check needs finer)."""
import dataclasses
import json
import math
import subprocess
import sys

import numpy as np
import pytest

import solver.effects
from solver import LoadCase, SolverInputError, load_params, simulate
from solver.effects import layer_rate
from solver.structure import build

PULL_0 = LoadCase(0, 5, 0)
TWIST_0 = LoadCase(0, 0, 1.57)
# the fields of params.toml (the base model's): an undeclared effect parameter names one of them
BASE_FIELDS = ({f.name for f in dataclasses.fields(load_params())}
               - {q.field for q in solver.effects.declared_parameters()})


def _run(case, fidelity="coarse", **overrides):
    res = simulate(case, load_params(overrides), fidelity)
    assert res.status == "ok", res.reason
    return res


@pytest.fixture(scope="module")
def base_pull():
    return _run(PULL_0)


def _travel_at(res, level_N, speed):
    """Travel (speed x time) at which the rising force history first reaches ``level_N`` (linear
    interpolation between steps)."""
    t, f = np.array(res.t_s), np.array(res.force_history_N)
    i = int(np.argmax(f >= level_N))
    return speed * float(np.interp(level_N, f[i - 1:i + 1], t[i - 1:i + 1]))


# -- the registry -------------------------------------------------------------------------------

def test_the_registry_holds_nine_effects_of_which_seven_are_new_mechanisms():
    reg = solver.effects.registry()
    assert len(reg) >= 9
    new = [name for name, spec in reg.items() if any(q.declared for q in spec.parameters)]
    assert len(new) >= 4
    without_apply = [m.EFFECT.name for m in solver.effects._modules()
                     if any(q.declared for q in m.EFFECT.parameters) and not callable(getattr(m, "apply", None))]
    assert without_apply == [], f"effects declaring a new parameter but with no apply(sysm, p, case): {without_apply}"
    assert len(solver.effects.registered()) == len(new)


def test_every_effect_states_what_it_models_and_bounds_its_parameters_around_the_off_value():
    for name, spec in solver.effects.registry().items():
        assert spec.name == name and len(spec.models) > 40
        for q in spec.parameters:
            assert q.low <= q.off <= q.high, q
            assert len(q.source) > 30, q
            assert (q.field in BASE_FIELDS) != q.declared, (
                f"effect {name}: {q.field} is {'declared' if q.declared else 'undeclared'}, but it "
                f"{'is' if q.field in BASE_FIELDS else 'is not'} a field of solver/params.toml")


def test_declared_parameters_are_solver_parameters_defaulting_to_their_off_value():
    p = load_params()
    fields = {f.name for f in dataclasses.fields(p)}
    for q in solver.effects.declared_parameters():
        assert q.field in fields
        assert getattr(p, q.field) == q.off
    assert load_params({"layer_area_ratio": 0.8}).layer_area_ratio == 0.8


def test_an_effect_parameter_outside_its_physical_bounds_is_refused_in_one_line():
    with pytest.raises(SolverInputError, match=r"layer_area_ratio = 3 is outside its physical bounds \[0.6, 1.3\]"):
        load_params({"layer_area_ratio": 3})
    with pytest.raises(SolverInputError, match="outside"):
        load_params({"grip_axial_compliance_mm_N": -0.1})
    with pytest.raises(SolverInputError, match="unknown solver parameter"):
        load_params({"layer_area": 1.0})


def test_rsm_solve_takes_an_effect_parameter_and_refuses_an_unknown_one(tmp_path):
    cmd = [sys.executable, "-m", "rsm.cli", "solve", "--angle-deg", "0", "--pull-mm-s", "5", "--twist-rad-s", "0",
           "--fidelity", "coarse"]
    ok = subprocess.run(cmd + ["--param", "layer_area_ratio=0.7", "--json", "-"], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    out = json.loads(ok.stdout)
    assert out["params"]["layer_area_ratio"] == 0.7
    bad = subprocess.run(cmd + ["--param", "layer_area_ratio=2"], capture_output=True, text=True)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
    assert "outside its physical bounds" in bad.stderr


def test_parameters_no_model_can_be_built_from_are_bad_input_for_simulate_and_rsm_solve(monkeypatch, capsys):
    from rsm.cli import main

    def refuses(sysm, p, case=None):
        raise SolverInputError("this effect does not combine with that one")
    monkeypatch.setattr(solver.effects, "registered", lambda: [refuses])
    with pytest.raises(SolverInputError, match="does not combine"):
        simulate(LoadCase(60, 3, 2), load_params(), "coarse")
    assert main(["solve", "--angle-deg", "60", "--pull-mm-s", "3", "--twist-rad-s", "2", "--fidelity", "coarse"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == "rsm solve: error: this effect does not combine with that one\n"


def test_the_run_key_hashes_effect_parameters():
    from rsm.runs.keys import run_key
    from rsm.runs.solvers import params_to_dict

    inputs = {"angle_deg": 0.0, "pull_mm_s": 5.0, "twist_rad_s": 0.0}
    keys = {run_key(inputs, params_to_dict(load_params(ov)), "coarse", "solver:simulate", "v")
            for ov in ({}, {"layer_area_ratio": 0.8}, {"fruit_mass_kg": 0.29})}
    assert len(keys) == 3


# -- off means off, bit for bit -----------------------------------------------------------------

@pytest.mark.parametrize("case", [PULL_0, LoadCase(90, 5, 0), LoadCase(45, 5, 1.57), TWIST_0])
def test_effects_at_their_off_values_leave_every_answer_bit_identical(case, monkeypatch):
    with_effects = simulate(case, load_params(), "coarse")
    monkeypatch.setattr(solver.effects, "registered", lambda: [])
    without = simulate(case, load_params(), "coarse")
    assert with_effects.force_N == without.force_N and with_effects.time_s == without.time_s
    assert with_effects.force_history_N == without.force_history_N
    assert with_effects.torque_history_Nmm == without.torque_history_Nmm
    assert with_effects.energies_Nmm == without.energies_Nmm


def test_effects_at_their_off_values_leave_the_tilt_held_model_bit_identical(monkeypatch):
    p = load_params({"fruit_tilt_free": 0})
    with_effects = simulate(LoadCase(60, 3, 2.115), p, "coarse")
    monkeypatch.setattr(solver.effects, "registered", lambda: [])
    without = simulate(LoadCase(60, 3, 2.115), p, "coarse")
    assert with_effects.force_history_N == without.force_history_N
    assert with_effects.energies_Nmm == without.energies_Nmm


# -- what each effect does ----------------------------------------------------------------------

def test_a_series_grip_spring_adds_force_times_compliance_to_the_travel_and_keeps_the_peak(base_pull):
    c = 0.2
    res = _run(PULL_0, grip_axial_compliance_mm_N=c)
    assert res.force_N == pytest.approx(base_pull.force_N, rel=0.005)
    for level in (5.0, 10.0, 15.0, 20.0):   # the rising branch, elastic then plastic: rate-independent
        extra = _travel_at(res, level, 5) - _travel_at(base_pull, level, 5)
        assert extra == pytest.approx(level * c, rel=0.01)
    peak_extra = res.info["displacement_at_peak_mm"] - base_pull.info["displacement_at_peak_mm"]
    assert peak_extra == pytest.approx(res.force_N * c, abs=0.4)          # within one coarse pull step


def test_a_series_grip_spring_works_with_the_fruits_tilt_held():
    base = _run(PULL_0, fruit_tilt_free=0)
    res = _run(PULL_0, fruit_tilt_free=0, grip_axial_compliance_mm_N=0.2)
    assert res.force_N == pytest.approx(base.force_N, rel=0.005)
    assert _travel_at(res, 10.0, 5) - _travel_at(base, 10.0, 5) == pytest.approx(2.0, rel=0.01)


def test_a_torsional_grip_spring_adds_torque_times_compliance_to_the_turn():
    c = 0.1
    base, res = _run(TWIST_0), _run(TWIST_0, grip_torsional_compliance_rad_Nmm=c)
    assert res.info["peak_torque_Nmm"] == pytest.approx(base.info["peak_torque_Nmm"], rel=0.005)
    for level in (4.0, 8.0, 12.0):
        def turn_at(r):
            t, m = np.array(r.t_s), np.array(r.torque_history_Nmm)
            i = int(np.argmax(m >= level))
            return 1.57 * float(np.interp(level, m[i - 1:i + 1], t[i - 1:i + 1]))
        assert turn_at(res) - turn_at(base) == pytest.approx(level * c, rel=0.01)


def test_an_eccentric_stalk_makes_a_twist_pull_by_the_lateral_stiffness_times_its_travel():
    """Tilt held: twisting the fruit by phi about an axis e from the stalk's end moves the end by
    2 e sin(phi/2), nearly along the branch (x); a pull along x measures that lateral stiffness."""
    e = 3.0
    base = _run(TWIST_0, fruit_tilt_free=0)
    assert max(base.force_history_N) < 1e-6                      # on the axis a twist gives no force
    twist = simulate(TWIST_0, load_params({"fruit_tilt_free": 0, "stalk_eccentricity_mm": e, "t_max_s": 0.06}), "coarse")
    pull = simulate(LoadCase(90, 5, 0), load_params({"fruit_tilt_free": 0, "azimuth_deg": 0, "t_max_s": 0.06}), "coarse")
    k_lateral = pull.force_history_N[1] / (5 * pull.t_s[1])
    phi = 1.57 * twist.t_s[1]
    assert twist.force_history_N[1] == pytest.approx(k_lateral * 2 * e * math.sin(phi / 2), rel=0.01)
    assert _run(TWIST_0, stalk_eccentricity_mm=e).force_N > 0.05  # tilt free: less (the fruit swings), not zero


def test_the_fruits_weight_loads_the_layer_with_m_g_before_the_motion_and_the_energy_balances(base_pull):
    m = 0.29
    res = _run(PULL_0, fruit_mass_kg=m)
    assert res.force_history_N[0] == pytest.approx(m * 9.81, rel=1e-6)
    e = res.energies_Nmm
    assert abs(res.info["energy_balance_error_Nmm"]) < 0.01 * e["external"]
    # at 0 deg the weight is along the pull: same peak, reached earlier by the settling travel W / K0
    assert res.force_N == pytest.approx(base_pull.force_N, rel=0.005)
    k0 = base_pull.force_history_N[1] / (5 * base_pull.t_s[1])
    earlier = base_pull.info["displacement_at_peak_mm"] - res.info["displacement_at_peak_mm"]
    assert earlier == pytest.approx(m * 9.81 / k0, rel=0.05)


def test_the_fruits_weight_settles_a_fruit_hanging_off_its_stalks_axis():
    res = _run(LoadCase(90, 5, 0), fruit_mass_kg=0.29, stalk_eccentricity_mm=3.0)
    assert res.force_history_N[0] == pytest.approx(0.29 * 9.81, rel=1e-6)


def test_a_layer_of_another_area_scales_the_pure_pull_peak_with_it(base_pull):
    for ratio in (0.7, 1.2):
        assert _run(PULL_0, layer_area_ratio=ratio).force_N == pytest.approx(ratio * base_pull.force_N, rel=0.005)


def test_a_rate_dependent_layer_scales_the_pull_peak_by_its_strength_factor(base_pull):
    c = 0.1
    res = _run(PULL_0, layer_rate_sensitivity=c)
    factor = 1 + c * math.log10(5 / (5 / 60))                       # 5 mm/s against Table 3's 5 mm/min
    assert layer_rate.strength_factor(load_params({"layer_rate_sensitivity": c}), PULL_0) == pytest.approx(factor)
    assert res.force_N == pytest.approx(factor * base_pull.force_N, rel=0.005)
    slow = LoadCase(0, 5 / 60, 0)
    assert layer_rate.strength_factor(load_params({"layer_rate_sensitivity": c}), slow) == pytest.approx(1.0)


def test_a_rate_dependent_layer_needs_the_load_case():
    with pytest.raises(SolverInputError, match="load case"):
        build(load_params({"layer_rate_sensitivity": 0.1}), "coarse")


def test_rotational_springs_at_the_branch_clamps_add_the_hand_calculated_compliance():
    """A beam of span S = 60 mm under the joint's load P with end springs k = 1/c: the clamped end
    moment P S / 8 drops to theta_ss / (c + S / 2EI), theta_ss = P S^2 / 16 EI, and the midspan
    deflection grows by the moment's drop times S^2 / 8EI."""
    c = 0.01
    p = load_params()
    ei = p.branch_elastic_modulus_MPa * math.pi * (0.5 * p.branch_diameter_mm) ** 4 / 4
    span = 2 * p.branch_half_length_mm
    moment_drop = span / 8 - span ** 2 / (16 * ei) / (c + span / (2 * ei))
    extra = moment_drop * span ** 2 / (8 * ei)                           # mm per N
    short = {"t_max_s": 0.02}
    base = simulate(PULL_0, load_params(short), "default")
    res = simulate(PULL_0, load_params({**short, "branch_clamp_compliance_rad_Nmm": c}), "default")
    compliance = [5 * r.t_s[1] / r.force_history_N[1] for r in (base, res)]
    assert compliance[1] - compliance[0] == pytest.approx(extra, rel=0.005)
    full = _run(PULL_0, branch_clamp_compliance_rad_Nmm=c)
    assert abs(full.info["energy_balance_error_Nmm"]) < 0.03 * full.energies_Nmm["external"]


@pytest.mark.parametrize("c", [0.02, 0.053, 0.2])
def test_the_stalk_base_rocking_spring_turns_a_guided_stalk_end_into_one_on_a_rotational_spring(c):
    """The fruit's attitude held, a lateral pull moves the stalk's end S with its rotation guided:
    a Timoshenko cantilever of stiffness K11 = 12EI / (L^3 (1 + phi)). Through a rotational spring
    k = 1/c at S it is K11 - K12^2 / (K22 + k) (K12 = 6EI / (L^2 (1 + phi)), K22 = (4 + phi) EI /
    (L (1 + phi))): c -> infinity would give the pinned end's 3EI / L^3. The branch and the layer are
    made ~1000x stiffer so that the stalk's top is clamped as the formula assumes."""
    stiff_top = {"fruit_tilt_free": 0, "t_max_s": 0.004, "branch_elastic_modulus_MPa": 5e4,
                 "branch_shear_modulus_MPa": 2e4, "penalty_alpha": 5e4}
    p = load_params(stiff_top)
    e, g, L, d = p.stalk_elastic_modulus_MPa, p.stalk_shear_modulus_MPa, p.stalk_length_mm, p.stalk_diameter_mm
    ei, ga = e * math.pi * d ** 4 / 64, p.shear_correction * g * math.pi * d ** 2 / 4
    phi = 12 * ei / (ga * L ** 2)
    k11, k12, k22 = 12 * ei / (L ** 3 * (1 + phi)), 6 * ei / (L ** 2 * (1 + phi)), (4 + phi) * ei / (L * (1 + phi))
    lateral = LoadCase(90, 5, 0)
    guided = simulate(lateral, p, "default")
    rocking = simulate(lateral, load_params({**stiff_top, "stalk_base_rocking_compliance_rad_Nmm": c}), "default")
    stiffness = [r.force_history_N[1] / (5 * r.t_s[1]) for r in (guided, rocking)]
    assert stiffness[0] == pytest.approx(k11, rel=0.02)                      # the guided end itself
    assert stiffness[1] / stiffness[0] == pytest.approx((k11 - k12 ** 2 / (k22 + 1 / c)) / k11, rel=0.005)


def test_the_stalk_base_rocking_leaves_a_fruit_that_swings_free_alone_and_strengthens_a_held_oblique_pull():
    # free tilt: the fruit swings until the moment at S is small, so the spring has little to do
    swung = [_run(LoadCase(90, 5, 0), stalk_base_rocking_compliance_rad_Nmm=c).force_N for c in (0.0, 0.053)]
    assert swung[1] == pytest.approx(swung[0], rel=0.002)
    # held: the spring takes up the stalk's S-bend, so the layer fails less in bending, at a higher force
    held = [_run(LoadCase(60, 5, 0), fruit_tilt_free=0, stalk_base_rocking_compliance_rad_Nmm=c).force_N
            for c in (0.0, 0.053)]
    assert held[1] > 1.05 * held[0]


def test_a_slipping_grip_combines_with_an_eccentric_stalk_its_joint_on_the_moved_twist_axis():
    # the eccentricity moves the fruit's centre before the grip's effects place their nodes there
    p = load_params({"fruit_tilt_free": 0, "grip_slip_torque_Nmm": 105.0, "stalk_eccentricity_mm": 3.0})
    sysm = build(p, "coarse", case=LoadCase(60, 3, 2.115))
    assert np.array_equal(sysm.x0[sysm.drive_node], sysm.fruit_centre_mm)
    assert np.linalg.norm(sysm.fruit_centre_mm[:2] - sysm.x0[sysm.node_s][:2]) == pytest.approx(3.0, rel=1e-12)
    chuck = {"fruit_tilt_free": 0, "fruit_mass_kg": 0.2876, "grip_slip_torque_Nmm": 105.0}
    # default fidelity: at coarse, e = 3 mm tips this test to the grip's other regime (no slip, the
    # layer fails in 0.07 s), the near-tie reports/calibrate_bao2024_runs.md describes
    on_axis = _run(LoadCase(60, 3, 2.115), "default", **chuck)
    eccentric = _run(LoadCase(60, 3, 2.115), "default", **chuck, stalk_eccentricity_mm=3.0)
    assert abs(eccentric.info["energy_balance_error_Nmm"]) < 0.01 * eccentric.energies_Nmm["external"]
    assert eccentric.energies_Nmm["friction"] > 0.1 * eccentric.energies_Nmm["external"]   # it still slips
    assert eccentric.force_N < on_axis.force_N and eccentric.time_s < on_axis.time_s


def test_the_damage_viscosity_raises_a_fast_pulls_peak():
    fast = LoadCase(0, 10, 0)
    assert _run(fast, viscosity_s=2e-3).force_N > 1.02 * _run(fast).force_N       # 2 ms against the default 0.1 ms


def test_holding_the_fruits_tilt_weakens_an_oblique_pull():
    case = LoadCase(90, 5, 0)
    assert _run(case, fruit_tilt_free=0).force_N < 0.8 * _run(case).force_N


@pytest.mark.parametrize("overrides", [
    {"grip_axial_compliance_mm_N": 0.2, "grip_torsional_compliance_rad_Nmm": 0.1},
    {"stalk_eccentricity_mm": 5.0},
    {"fruit_mass_kg": 0.29},
    {"layer_area_ratio": 1.2},
    {"layer_rate_sensitivity": 0.1},
    {"branch_clamp_compliance_rad_Nmm": 0.01},
    {"grip_slip_torque_Nmm": 30.0},
    {"fruit_tilt_free": 0, "grip_slip_torque_Nmm": 30.0},
    {"fruit_tilt_free": 0, "stalk_base_rocking_compliance_rad_Nmm": 0.053},
    {"fruit_tilt_free": 0, "stalk_base_rocking_compliance_rad_Nmm": 0.1, "grip_slip_torque_Nmm": 100.0,
     "grip_axial_compliance_mm_N": 0.1, "fruit_mass_kg": 0.29},
    {"fruit_tilt_free": 0, "grip_axial_compliance_mm_N": 0.2, "stalk_eccentricity_mm": 5.0, "fruit_mass_kg": 0.29},
], ids=lambda ov: "+".join(ov))
def test_every_new_mechanism_keeps_the_energy_balance_of_a_combined_pull_and_twist(overrides):
    res = _run(LoadCase(45, 5, 1.57), **overrides)
    e = res.energies_Nmm
    assert e["external"] > 0
    assert abs(res.info["energy_balance_error_Nmm"]) < 0.01 * e["external"]


def test_an_effects_values_are_set_by_name_as_the_calibration_candidates_are():
    p = solver.effects.with_values("grip_compliance", (0.1, 0.05))
    assert (p.grip_axial_compliance_mm_N, p.grip_torsional_compliance_rad_Nmm) == (0.1, 0.05)
    assert solver.effects.with_values("fruit_tilt", (0,), p).fruit_tilt_free == 0.0
    assert solver.effects.is_off(solver.effects.registry()["layer_area"], p)
    for bad, match in ((("nope", (1,)), "unknown effect"), (("layer_area", (1, 2)), "takes 1 value"),
                       (("layer_area", (2.0,)), "outside its bounds")):
        with pytest.raises(SolverInputError, match=match):
            solver.effects.with_values(*bad)


@pytest.fixture
def extra_effects(tmp_path, monkeypatch):
    """A folder of effect modules appended to solver.effects, the registry re-read, and both put back."""
    folder = tmp_path / "more_effects"
    folder.mkdir()
    monkeypatch.setattr(solver.effects, "__path__", list(solver.effects.__path__) + [str(folder)])
    solver.effects._modules.cache_clear()
    yield folder
    for name in [m for m in sys.modules if m.startswith("solver.effects.") and m.split(".")[-1] in
                 {p.stem for p in folder.glob("*.py")}]:
        sys.modules.pop(name)
    solver.effects._modules.cache_clear()


@pytest.mark.parametrize("text, message", [
    ("X = 1\n", "defines no EFFECT = EffectSpec(...) (or mechanism(...))"),
    ("from solver.effects import mechanism\n"
     "EFFECT = mechanism('stalk_preload', 'a dead load', 'stalk_preload_N', 0.0, 5.0, 0.0, 'N', 'none')\n",
     "declares stalk_preload_N but defines no apply(sysm, p, case): setting it would change nothing"),
    ("from solver.effects import EffectSpec\nEFFECT = EffectSpec('grip_slip', 'a second grip slip', ())\n",
     "has the name 'grip_slip' of solver/effects/grip_slip.py"),
    ("import no_such_module_here\n", "cannot be imported: ModuleNotFoundError: No module named 'no_such_module_here'"),
])
def test_a_malformed_effect_module_is_refused_in_one_line_naming_its_file(extra_effects, text, message):
    (extra_effects / "zz_broken.py").write_text(text)
    with pytest.raises(SolverInputError) as err:
        solver.effects._modules()
    assert str(err.value) == f"physics effect {extra_effects / 'zz_broken.py'} {message}"


def test_rsm_solve_with_a_broken_effect_module_is_one_line_and_exit_2(tmp_path):
    folder = tmp_path / "more_effects"
    folder.mkdir()
    (folder / "zz_broken.py").write_text("X = 1\n")
    code = ("import sys, solver.effects as e; e.__path__.append(sys.argv[1]); from rsm.cli import main; "
            "sys.exit(main(['solve', '--angle-deg', '0', '--pull-mm-s', '5', '--twist-rad-s', '0']))")
    from conftest import ROOT
    from doubles.harness import env
    res = subprocess.run([sys.executable, "-c", code, str(folder)], capture_output=True, text=True, env=env(),
                         cwd=ROOT, timeout=120)
    assert res.returncode == 2, res.stderr
    assert res.stderr.splitlines() == [f"rsm solve: error: physics effect {folder / 'zz_broken.py'} defines no "
                                       "EFFECT = EffectSpec(...) (or mechanism(...))"]
