"""rsm run on designs over the apple's properties: a column named after a solver parameter sets it
for its row, and ``--input`` gives an input the design does not vary (rsm.runs.design)."""
import csv
from pathlib import Path

import pytest

from doubles import fake_solver
from doubles.harness import FAKE, read_json, write_design
from rsm.cli import main
from solver.interface import LoadCase


RED_FUJI = Path(__file__).resolve().parents[1] / "rsm" / "data" / "bao2024" / "population_red_fuji.toml"


def rsm_run(design, out, *extra, solver=FAKE):
    return main(["run", str(design), "-o", str(out), "--solver", solver, "--workers", "1", *map(str, extra)])


def results(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_a_column_named_after_a_solver_parameter_sets_it_for_its_row(tmp_path):
    design = write_design(tmp_path / "d.csv", [(1, 0, 10, 0, 20.0), (2, 0, 10, 0, 30.0)],
                          header="run,angle_deg,pull_mm_s,twist_rad_s,strength_N\n")
    assert rsm_run(design, tmp_path / "r.csv", "--json", tmp_path / "r.json") == 0
    rows = results(tmp_path / "r.csv")
    case = LoadCase(0.0, 10.0, 0.0)
    for row, strength in zip(rows, (20.0, 30.0)):
        expected = fake_solver.simulate(case, fake_solver.load_params({"strength_N": strength}), "default")
        assert row["strength_N"] == str(strength) and float(row["force_N"]) == expected.force_N
    assert rows[0]["run_key"] != rows[1]["run_key"]
    assert read_json(tmp_path / "r.json")["design_parameters"] == ["strength_N"]


def test_a_parameter_column_overrides_a_parameter_file_but_not_an_explicit_param(tmp_path, capsys):
    design = write_design(tmp_path / "d.csv", [(1, 0, 10, 0, 20.0)], header="run,angle_deg,pull_mm_s,twist_rad_s,strength_N\n")
    params = tmp_path / "p.toml"
    params.write_text("strength_N = 50.0\n")
    assert rsm_run(design, tmp_path / "r.csv", "--params", params) == 0
    expected = fake_solver.simulate(LoadCase(0.0, 10.0, 0.0), fake_solver.load_params({"strength_N": 20.0}), "default")
    assert float(results(tmp_path / "r.csv")[0]["force_N"]) == expected.force_N
    assert rsm_run(design, tmp_path / "r2.csv", "--param", "strength_N=50") == 2
    err = capsys.readouterr().err.strip()
    assert err == f"rsm run: error: --param strength_N is also a column of the design {design}"


@pytest.mark.parametrize("header, row, message", [
    ("angle_deg,pull_mm_s,twist_rad_s,strength_N", (0, 10, 0, "strong"), "strength_N: 'strong' is not a number"),
    ("angle_deg,pull_mm_s,twist_rad_s,strenght_N", (0, 10, 0, 20), "did you mean 'strength_N'?"),
    ("angle_deg,pull_mm_s,twist_rad_s,colour", (0, 10, 0, 20), "is not a solver input or a solver parameter"),
])
def test_a_bad_parameter_column_is_one_line_exit_2_before_any_run(tmp_path, capsys, header, row, message):
    design = write_design(tmp_path / "d.csv", [row], header=header + "\n")
    assert rsm_run(design, tmp_path / "r.csv") == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("rsm run: error: ") and "\n" not in err and message in err
    assert not (tmp_path / "runs.sqlite").exists()


def test_a_value_the_solver_refuses_names_its_row_before_any_run(tmp_path, capsys):
    design = write_design(tmp_path / "d.csv", [(0, 5, 0, 20.0), (0, 5, 0, -3.0)],
                          header="angle_deg,pull_mm_s,twist_rad_s,stalk_length_mm\n")
    assert rsm_run(design, tmp_path / "r.csv", solver="solver:simulate") == 2
    err = capsys.readouterr().err.strip()
    assert err == f"rsm run: error: design {design} row 2: stalk_length_mm = -3 must be positive"
    assert not (tmp_path / "runs.sqlite").exists()


def test_an_input_the_design_does_not_vary_is_given_once_and_written_as_a_column(tmp_path):
    design = write_design(tmp_path / "d.csv", [(1, 20.0), (2, 30.0)], header="run,strength_N\n")
    assert rsm_run(design, tmp_path / "r.csv", "--input", "angle_deg=45", "--input", "pull_mm_s=5",
                   "--input", "twist_rad_s=1.5") == 0
    rows = results(tmp_path / "r.csv")
    assert list(rows[0])[:6] == ["run", "strength_N", "angle_deg", "pull_mm_s", "twist_rad_s", "force_N"]
    expected = fake_solver.simulate(LoadCase(45.0, 5.0, 1.5), fake_solver.load_params({"strength_N": 30.0}), "default")
    assert [rows[1][k] for k in ("angle_deg", "pull_mm_s", "twist_rad_s")] == ["45", "5", "1.5"]
    assert float(rows[1]["force_N"]) == expected.force_N


@pytest.mark.parametrize("extra, message", [
    (["--input", "angle_deg=45", "--input", "pull_mm_s=5"], "lacks the solver input column twist_rad_s (or give one "
     "value for every run: --input twist_rad_s=VALUE)"),
    (["--input", "angle_deg=45", "--input", "pull_mm_s=5", "--input", "twist_rad_s=fast"],
     "--input twist_rad_s: 'fast' is not a number"),
    (["--input", "angle_deg=45", "--input", "angle_deg=50"], "--input angle_deg is given twice"),
    (["--input", "angle_deg45"], "--input 'angle_deg45' must be NAME=VALUE"),
    (["--input", "strength_N=3"], "--input strength_N: the solver has no input of that name"),
    (["--input", "angle_deg=-45", "--input", "pull_mm_s=5", "--input", "twist_rad_s=0"], "angle_deg"),
])
def test_bad_fixed_inputs_are_one_line_exit_2_before_any_run(tmp_path, capsys, extra, message):
    design = write_design(tmp_path / "d.csv", [(1, 20.0)], header="run,strength_N\n")
    assert rsm_run(design, tmp_path / "r.csv", *extra) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("rsm run: error: ") and "\n" not in err and message in err
    assert not (tmp_path / "runs.sqlite").exists()


def test_a_fixed_input_the_design_has_as_a_column_is_refused(tmp_path, capsys):
    design = write_design(tmp_path / "d.csv", [(1, 0, 10, 0)])
    assert rsm_run(design, tmp_path / "r.csv", "--input", "angle_deg=45") == 2
    assert "has a column angle_deg already" in capsys.readouterr().err


def test_a_population_refuses_a_design_column_it_also_draws(tmp_path, capsys):
    design = write_design(tmp_path / "d.csv", [(0, 5, 0, 20.0)], header="angle_deg,pull_mm_s,twist_rad_s,stalk_length_mm\n")
    population = RED_FUJI
    assert rsm_run(design, tmp_path / "r.csv", "--population", population, "--samples", 2, solver="solver:simulate") == 2
    err = capsys.readouterr().err.strip()
    assert err == f"rsm run: error: design {design}: column stalk_length_mm is also drawn by the population {population}"


def test_a_population_keeps_a_design_column_it_does_not_draw_for_every_apple_of_its_row(tmp_path):
    from rsm.population import read_population
    from rsm.population.study import apple_params
    from rsm.runs.design import read_design
    from rsm.runs.solvers import params_to_dict, resolve_solver, solver_defaults
    from solver import load_params

    design_path = write_design(tmp_path / "d.csv", [(0, 5, 0, 2.0), (0, 5, 0, 4.0)],
                               header="angle_deg,pull_mm_s,twist_rad_s,stalk_shear_modulus_MPa\n")
    ref = resolve_solver("solver:simulate")
    design = read_design(design_path, ref.io, solver_defaults(ref))
    population = read_population(RED_FUJI, params_to_dict(load_params()))
    _, row_params = apple_params(population, design, 3, 0, {}, load_params)
    assert [p["stalk_shear_modulus_MPa"] for _, p in row_params] == [2.0] * 3 + [4.0] * 3
    assert len({p["stalk_length_mm"] for _, p in row_params}) == 6      # the drawn ones still vary


def test_the_layer_stays_on_a_changed_branch_unless_its_offset_is_given():
    """solver/params.toml: the joint offset is one branch radius unless set (the population file's
    rule too), so a design over branch_diameter_mm does not put the layer inside or off the branch."""
    from solver import load_params

    assert load_params().joint_offset_mm == 3.1 == 0.5 * load_params().branch_diameter_mm
    assert load_params({"branch_diameter_mm": 4.0}).joint_offset_mm == 2.0
    assert load_params({"branch_diameter_mm": 4.0, "joint_offset_mm": 1.0}).joint_offset_mm == 1.0


def test_a_stalk_length_column_gives_what_rsm_solve_gives_with_that_length(tmp_path):
    from solver import load_params, simulate

    design = write_design(tmp_path / "d.csv", [(1, 15.0), (2, 25.0)], header="run,stalk_length_mm\n")
    assert rsm_run(design, tmp_path / "r.csv", "--fidelity", "coarse", "--input", "angle_deg=0", "--input",
                   "pull_mm_s=5", "--input", "twist_rad_s=0", solver="solver:simulate") == 0
    rows = results(tmp_path / "r.csv")
    for row, length in zip(rows, (15.0, 25.0)):
        direct = simulate(LoadCase(0.0, 5.0, 0.0), load_params({"stalk_length_mm": length}), fidelity="coarse")
        assert float(row["force_N"]) == direct.force_N and float(row["time_s"]) == direct.time_s


def test_the_readmes_study_over_the_apple_runs_as_written(tmp_path, monkeypatch):
    """The README's example (Conventions, 'Designs over the apple'), at coarse fidelity for speed."""
    import shlex

    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    bullet = text[text.index("**Designs over the apple"):]
    commands = [line.strip() for line in bullet.splitlines()[:20] if line.startswith("      rsm ")]
    assert [c.split()[1] for c in commands] == ["design", "run", "fit"]
    monkeypatch.chdir(tmp_path)
    for command in commands:
        argv = shlex.split(command)[1:]
        if argv[0] == "run":
            argv += ["--fidelity", "coarse", "--workers", "1"]
        assert main(argv) == 0, command
    fit = read_json(tmp_path / "fit.json")
    assert list(fit["responses"]) == ["force_N", "time_s"]
    assert [f["name"] for f in fit["factors"]] == ["stalk_length_mm", "branch_diameter_mm"]
