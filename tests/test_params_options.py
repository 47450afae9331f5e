"""--params FILE.toml, --setup NAME and --setups FILE.toml on rsm run, solve and validate."""
import json

import pytest

from doubles.harness import FAKE, store_rows, write_design
from rsm.cli import main
from rsm.errors import RsmInputError
from rsm.runs.paramfiles import compose_overrides, read_params_file, read_setups, resolve_setup

DEFAULTS = {"stiffness_N_mm": 15.5, "strength_N": 24.5, "viscosity_s": 1e-3, "mixed_mode_law": "power"}


def write(path, text):
    path.write_text(text)
    return path


def test_a_params_file_in_the_format_of_params_toml_is_read_flat_with_its_sections(tmp_path):
    path = write(tmp_path / "p.toml", "[layer]\nstrength_N = 20  # int becomes float\n[x]\nmixed_mode_law = 'bk'\n")
    assert read_params_file(path, DEFAULTS) == {"strength_N": 20.0, "mixed_mode_law": "bk"}


@pytest.mark.parametrize("text, message", [
    ("grip_N_mm = 3\n", "no parameter 'grip_N_mm'"),
    ("[a]\nstrength_N = 1\n[b]\nstrength_N = 2\n", "strength_N is given twice"),
    ("strength_N = 'strong'\n", "is not a number"),
    ("strength_N = true\n", "is not a number"),
    ("strength_N = nan\n", "not a finite number"),
    ("mixed_mode_law = 2\n", "must be a string"),
    ("strength_N = \n", "not valid TOML"),
    ("[a.b]\nstrength_N = 1\n", "nested"),
])
def test_a_bad_params_file_is_one_line(tmp_path, text, message):
    with pytest.raises(RsmInputError, match=message) as err:
        read_params_file(write(tmp_path / "p.toml", text), DEFAULTS)
    assert "\n" not in str(err.value)


def test_a_setup_overrides_only_what_it_names_and_param_wins_over_both(tmp_path):
    setups = read_setups(write(tmp_path / "s.toml", "[rig]\nparams = { strength_N = 30.0 }\n"), DEFAULTS)
    merged = compose_overrides({"strength_N": 20.0, "viscosity_s": 2e-3}, setups["rig"], {"viscosity_s": 5e-3})
    assert merged == {"strength_N": 30.0, "viscosity_s": 5e-3}


def test_setups_without_setup_and_an_unknown_setup_are_refused(tmp_path):
    path = write(tmp_path / "s.toml", "[rig]\nparams = { strength_N = 30.0 }\n")
    with pytest.raises(RsmInputError, match="--setups FILE needs --setup NAME"):
        resolve_setup(None, path, DEFAULTS)
    with pytest.raises(RsmInputError, match="no such setup in .* \\(it has rig\\)"):
        resolve_setup("claw", path, DEFAULTS)


@pytest.fixture
def design(tmp_path):
    return write_design(tmp_path / "design.csv", [(1, 0, 10, 0), (2, 45, 5, 1.57)])


def run(design, out, *extra):
    return main(["run", str(design), "-o", str(out), "--solver", FAKE, "--workers", "1", *map(str, extra)])


def test_different_params_from_a_file_or_a_setup_never_share_a_stored_run(design, tmp_path):
    params = write(tmp_path / "p.toml", "strength_N = 20.0\n")
    setups = write(tmp_path / "s.toml", "[rig]\nparams = { stiffness_N_mm = 9.0 }\n")
    assert run(design, tmp_path / "a.csv", "--store", tmp_path / "s.sqlite") == 0
    assert run(design, tmp_path / "b.csv", "--store", tmp_path / "s.sqlite", "--params", params) == 0
    assert run(design, tmp_path / "c.csv", "--store", tmp_path / "s.sqlite", "--params", params,
               "--setup", "rig", "--setups", setups, "--json", tmp_path / "c.json") == 0
    # the file's values given as --param are the same runs as the file: reused, not solved again
    assert run(design, tmp_path / "d.csv", "--store", tmp_path / "s.sqlite", "--param", "strength_N=20",
               "--json", tmp_path / "d.json") == 0
    rows = store_rows(tmp_path / "s.sqlite")
    assert len(rows) == 6  # 2 runs x 3 parameter sets
    params_of = {json.loads(r["params_json"])["strength_N"] for r in rows}
    assert params_of == {24.5, 20.0}
    summary = json.loads((tmp_path / "c.json").read_text())
    assert summary["setup"] == "rig" and summary["params_overrides"] == {"strength_N": 20.0, "stiffness_N_mm": 9.0}
    assert json.loads((tmp_path / "d.json").read_text())["reused"] == 2


def test_run_refuses_an_unknown_name_in_a_params_file_before_any_run(design, tmp_path, capsys):
    params = write(tmp_path / "p.toml", "grip_N_mm = 3.0\n")
    argv = ["run", str(design), "-o", str(tmp_path / "a.csv"), "--solver", FAKE, "--params", str(params)]
    assert main(argv) == 2
    assert "the solver has no parameter 'grip_N_mm'" in capsys.readouterr().err
    assert not (tmp_path / "a.csv").exists() and not (tmp_path / "runs.sqlite").exists()


def test_solve_with_the_shipped_chuck_setup_holds_the_fruits_tilt(tmp_path, rsm_cli):
    out = tmp_path / "s.json"
    params = write(tmp_path / "p.toml", "[abscission_layer]\nviscosity_s = 2e-4\n")
    done = rsm_cli("solve", "--angle-deg", 0, "--pull-mm-s", 5, "--twist-rad-s", 0, "--fidelity", "coarse",
                   "--params", params, "--setup", "chuck", "--json", out)
    assert done.returncode == 0, done.stderr
    data = json.loads(out.read_text())
    assert data["params"]["fruit_tilt_free"] == 0.0 and data["params"]["viscosity_s"] == 2e-4
    assert data["setup"] == "chuck" and data["setup_overrides"] == {"fruit_tilt_free": 0.0, "fruit_mass_kg": 0.2876}


@pytest.mark.parametrize("command", [["solve", "--angle-deg", "0", "--pull-mm-s", "5", "--twist-rad-s", "0"],
                                     ["validate", "--no-sensitivity"]])
def test_solve_and_validate_answer_a_bad_params_file_or_setup_with_one_line_and_exit_2(tmp_path, rsm_cli, command):
    negative = write(tmp_path / "n.toml", "stalk_length_mm = -1.0\n")
    done = rsm_cli(*command, "--params", negative, cwd=tmp_path)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "must be positive" in done.stderr
    done = rsm_cli(*command, "--setup", "claw", cwd=tmp_path)
    assert done.returncode == 2 and "no such setup" in done.stderr and done.stderr.count("\n") == 1


def _calibrated_file(tmp_path, fidelity):
    return write(tmp_path / "cal.toml", f"# Written by rsm calibrate m.csv --fidelity {fidelity}\n"
                                        f"# rsm 0.1.0, solver 0.1.0+src.x, fidelity {fidelity}\n"
                                        "# Effects added: none\n[calibrated]\nviscosity_s = 2e-4\n")


def test_a_file_calibrated_at_another_fidelity_is_used_with_one_warning_line(tmp_path, rsm_cli):
    cal = _calibrated_file(tmp_path, "default")
    done = rsm_cli("solve", "--angle-deg", 0, "--pull-mm-s", 5, "--twist-rad-s", 0, "--fidelity", "coarse",
                   "--params", cal, "--json", tmp_path / "s.json")
    assert done.returncode == 0, done.stderr
    assert done.stderr.count("\n") == 1
    assert done.stderr.startswith("rsm solve: warning: ") and "calibrated at fidelity default, this uses coarse" in done.stderr
    assert json.loads((tmp_path / "s.json").read_text())["params"]["viscosity_s"] == 2e-4


def test_a_file_calibrated_at_the_same_fidelity_or_written_by_hand_gives_no_warning(tmp_path, rsm_cli):
    from rsm.runs.paramfiles import calibrated_fidelity

    by_hand = write(tmp_path / "p.toml", "# fidelity default\n# rsm 0.1.0, fidelity default\nviscosity_s = 2e-4\n")
    assert calibrated_fidelity(by_hand) is None and calibrated_fidelity(tmp_path / "missing.toml") is None
    for params in (_calibrated_file(tmp_path, "coarse"), by_hand):
        done = rsm_cli("solve", "--angle-deg", 0, "--pull-mm-s", 5, "--twist-rad-s", 0, "--fidelity", "coarse",
                       "--params", params, "--json", tmp_path / "s.json", "--force")
        assert done.returncode == 0 and done.stderr == "", done.stderr
