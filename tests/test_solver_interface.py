"""The solver's contract: statuses, bad input, determinism, parameters, and `rsm solve`."""
import dataclasses
import json
import subprocess
import sys

import pytest

from rsm.cli import main
from solver import LoadCase, RunResult, SolverInputError, SolverParams, load_params, simulate


def test_zero_speeds_return_no_load_at_once():
    res = simulate(LoadCase(30, 0, 0))
    assert res.status == "no_load" and res.force_N is None and res.time_s is None
    assert res.t_s == ()


def test_a_run_that_cannot_separate_in_time_reports_no_separation():
    res = simulate(LoadCase(0, 5, 0), load_params({"t_max_s": 0.2}), "coarse")
    assert res.status == "no_separation"
    assert res.force_N is None and res.time_s is None
    assert "0.2" in res.reason
    assert res.t_s[-1] == pytest.approx(0.2)


def test_a_run_whose_newton_iteration_cannot_converge_fails_with_a_reason():
    res = simulate(LoadCase(0, 5, 0), load_params({"newton_tol": 1e-300}), "coarse")
    assert res.status == "failed"
    assert "converge" in res.reason
    assert res.force_N is None


def test_ok_run_returns_plain_serialisable_data():
    res = simulate(LoadCase(45, 10, 1.57), fidelity="coarse")
    assert isinstance(res, RunResult) and res.status == "ok"
    assert res.force_N > 0 and res.time_s > 0
    assert max(res.force_history_N) == pytest.approx(res.force_N)
    assert len(res.t_s) == len(res.force_history_N) == len(res.torque_history_Nmm)
    assert set(res.energies_Nmm) == {"external", "elastic", "plastic", "dissipated", "viscous"}
    json.dumps(dataclasses.asdict(res), allow_nan=False)


_SNIPPET = ("import json, dataclasses; from solver import simulate, LoadCase; "
            "r = simulate(LoadCase(60, 5, 1.57), fidelity='coarse'); "
            "print(json.dumps([r.force_N.hex(), r.time_s.hex(), [x.hex() for x in r.force_history_N]]))")


def test_results_are_bit_identical_across_processes():
    outs = [subprocess.run([sys.executable, "-c", _SNIPPET], capture_output=True, text=True, check=True,
                           env={"OMP_NUM_THREADS": str(n), "OPENBLAS_NUM_THREADS": str(n), "PATH": ""}).stdout
            for n in (1, 2)]
    assert outs[0] == outs[1]
    res = simulate(LoadCase(60, 5, 1.57), fidelity="coarse")
    assert json.loads(outs[0])[0] == res.force_N.hex()


@pytest.mark.parametrize("bad, word", [
    ({"angle_deg": 190, "pull_mm_s": 5, "twist_rad_s": 0}, "angle_deg"),
    ({"angle_deg": 10, "pull_mm_s": -1, "twist_rad_s": 0}, "pull_mm_s"),
    ({"angle_deg": 10, "pull_mm_s": 1, "twist_rad_s": -0.5}, "twist_rad_s"),
])
def test_impossible_load_cases_raise_a_one_line_error_naming_the_value(bad, word):
    with pytest.raises(SolverInputError, match=word) as err:
        LoadCase(**bad)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("name", ["stalk_length_mm", "branch_diameter_mm", "stalk_elastic_modulus_MPa",
                                  "layer_mode1_energy_N_mm"])
def test_non_positive_geometry_or_material_values_are_refused(name):
    for value in (0.0, -3.0):
        with pytest.raises(SolverInputError, match=name):
            load_params({name: value})


@pytest.mark.parametrize("overrides, words", [
    ({"stalk_length_mm": 0.01}, "stalk_length_mm = 0.01 is less than stalk_diameter_mm = 2.7"),
    ({"stalk_diameter_mm": 25.0}, "stalk_length_mm = 19.3 is less than stalk_diameter_mm = 25"),
    ({"branch_diameter_mm": 500.0}, "branch_half_length_mm = 30 is less than branch_diameter_mm = 500"),
    ({"fruit_axial_diameter_mm": 2.0}, "stalk_diameter_mm = 2.7 is not less than fruit_axial_diameter_mm = 2"),
    ({"joint_offset_mm": 100.0}, "joint_offset_mm = 100 is more than the branch's radius (3.1 mm)"),
    ({"branch_diameter_mm": 4.0, "joint_offset_mm": 3.1}, "joint_offset_mm = 3.1 is more than the branch's radius (2 mm)"),
])
def test_a_geometry_the_beam_model_does_not_describe_is_refused(overrides, words):
    """A 0.01 mm stalk, a stalk thicker than the fruit or a layer off the branch gave numbers of no
    structure; each is now one line naming both values."""
    with pytest.raises(SolverInputError) as err:
        load_params(overrides)
    assert str(err.value).startswith(words) and "\n" not in str(err.value)


def test_the_geometry_limits_are_met_by_the_papers_extremes():
    """Table 1's shortest stalk with Section 2.2.1's thickest (+3 sd), and the layer on the surface
    of a thin branch, are inside the model's geometry."""
    p = load_params({"stalk_length_mm": 10.1, "stalk_diameter_mm": 3.6, "branch_diameter_mm": 1.8})
    assert p.joint_offset_mm == 0.9
    assert load_params({"joint_offset_mm": 0.0}).joint_offset_mm == 0.0


def test_unknown_parameter_names_and_non_numbers_are_refused():
    with pytest.raises(SolverInputError, match="stalk_lenght_mm"):
        load_params({"stalk_lenght_mm": 19})
    with pytest.raises(SolverInputError, match="viscosity_s"):
        load_params({"viscosity_s": "fast"})
    with pytest.raises(SolverInputError, match="mixed_mode_law"):
        load_params({"mixed_mode_law": "linear"})


def test_params_are_flat_hashable_scalars_with_paper_defaults():
    p = load_params()
    assert isinstance(p, SolverParams)
    values = dataclasses.asdict(p)
    assert all(isinstance(v, (int, float, str)) for v in values.values())
    json.dumps(values)
    assert hash(p) == hash(load_params())
    assert p.stalk_length_mm == 19.3 and p.layer_normal_strength_MPa == 4.283
    assert load_params({"viscosity_s": 1e-5}).viscosity_s == 1e-5


def test_rsm_solve_prints_the_responses(capsys):
    code = main(["solve", "--angle-deg", "60", "--pull-mm-s", "5", "--twist-rad-s", "0", "--fidelity", "coarse"])
    out = capsys.readouterr().out
    assert code == 0 and "status ok" in out and "force_N" in out


def test_rsm_solve_json_and_plot(tmp_path, capsys):
    png = tmp_path / "h.png"
    code = main(["solve", "--angle-deg", "30", "--pull-mm-s", "10", "--twist-rad-s", "1", "--fidelity", "coarse",
                 "--param", "viscosity_s=5e-5", "--json", "-", "--plot", str(png)])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["status"] == "ok" and data["params"]["viscosity_s"] == 5e-5
    assert data["force_N"] == pytest.approx(max(data["force_history_N"]))
    assert png.stat().st_size > 1000


def test_rsm_solve_bad_parameter_is_a_one_line_error(capsys):
    code = main(["solve", "--angle-deg", "30", "--pull-mm-s", "5", "--twist-rad-s", "0", "--param", "nope=1"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "nope" in err
