"""rsm calibrate: bad input is one line and exit 2 before any solve; the loop runs through the store."""
import json

import pytest

from rsm.reference import reference_path

MEASURED = reference_path("measured.csv")
HEADER = "source,group,angle_deg,pull_mm_s,twist_rad_s,quantity,value,sd,n\n"


def write(path, text):
    path.write_text(text)
    return path


@pytest.mark.parametrize("extra, message", [
    (["--effects", "no_such_effect"], "unknown effect 'no_such_effect'"),
    (["--effects", "fruit_tilt,fruit_tilt"], "named twice"),
    (["--alpha", "1.5"], "must be between 0 and 1"),
    (["--relative-noise", "-0.1"], "must be a fraction in (0, 1]"),
    (["--relative-noise", "5"], "must be a fraction in (0, 1] (0.05 for 5%)"),   # 5 meant as 5 %
    (["--design-setup", "claw", "--params-out", "p.toml"], "no such setup"),
    (["--design-setup", "chuck"], "--design-setup needs --params-out"),
    (["--scheduler", "not-a-url"], "--scheduler 'not-a-url' is not a Dask scheduler address"),
    (["--workers", "10000"], "'10000' must be at most 256"),
    (["--dask-local", "10000"], "'10000' must be at most 256"),
])
def test_bad_options_are_one_line_and_exit_2_before_any_solve(tmp_path, rsm_cli, extra, message):
    done = rsm_cli("calibrate", MEASURED, "--store", tmp_path / "s.sqlite", *extra, cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    # argparse's own refusals print the usage first, as for every rsm command; the error is one line
    assert message in done.stderr.splitlines()[-1]
    assert not (tmp_path / "s.sqlite").exists()


@pytest.mark.parametrize("body, message", [
    ("lab,g,0,5,0,force_kN,23,,\n", "unknown quantity 'force_kN'"),
    ("lab,g,0,5,0,force_N,,,\n", "the value is missing"),
    ("lab,g,0,5,0,force_N,23,-2,\n", "sd = -2 is negative"),
    ("lab,g,0,5,0,max_stress_MPa,4.2,,\n", "no row measures a quantity the solver predicts"),
    ("lab,g,0,5,0,force_N,23,,\n", "no replicates"),
])
def test_a_malformed_data_file_is_one_line_and_exit_2_before_any_solve(tmp_path, rsm_cli, body, message):
    data = write(tmp_path / "d.csv", HEADER + body)
    done = rsm_cli("calibrate", data, "--store", tmp_path / "s.sqlite", cwd=tmp_path)
    assert done.returncode == 2 and message in done.stderr and done.stderr.count("\n") == 1, done.stderr
    assert not (tmp_path / "s.sqlite").exists()


@pytest.mark.parametrize("body, message", [
    ("lab,g,0,1e6,0,force_N,23,1,\n", "line 3: pull_mm_s = 1e+06 is above the limit of 1000 mm/s"),
    ("lab,g,,5,5000,force_argmin_angle_deg,40,1,\n", "line 3: twist_rad_s = 5000 is above the limit of 1000 rad/s"),
])
def test_a_condition_the_solver_refuses_is_one_line_before_any_solve(tmp_path, rsm_cli, body, message):
    # the measurements' own checks let a pull of 1e6 mm/s through: the loop started solving the other rows
    data = write(tmp_path / "d.csv", HEADER + "lab,h,90,5,0,force_N,11,1,\n" + body)
    done = rsm_cli("calibrate", data, "--store", tmp_path / "s.sqlite", cwd=tmp_path, timeout=60)
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert message in done.stderr, done.stderr
    assert not (tmp_path / "s.sqlite").exists()


@pytest.mark.parametrize("cell, message", [
    ("-2", "line 3: stalk_diameter_mm = -2 must be positive"),
    ("30", "line 3: stalk_length_mm = 19.3 is less than stalk_diameter_mm = 30"),
])
def test_a_specimen_value_the_solver_refuses_is_one_line_before_any_solve(tmp_path, rsm_cli, cell, message):
    data = write(tmp_path / "d.csv", HEADER.rstrip("\n") + ",stalk_diameter_mm\n" + "lab,h,90,5,0,force_N,11,1,,2.8\n"
                 + f"lab,g,0,5,0,force_N,23,1,,{cell}\n")
    done = rsm_cli("calibrate", data, "--store", tmp_path / "s.sqlite", cwd=tmp_path, timeout=60)
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert done.stderr.strip().startswith(f"rsm calibrate: error: measurements {data} {message}"), done.stderr
    assert not (tmp_path / "s.sqlite").exists()


def test_data_of_one_group_cannot_test_a_candidate_held_out_and_is_refused_before_any_solve(tmp_path, rsm_cli):
    # leaving out the only group left no data to refit on: the "held-out" error was the in-sample one
    data = write(tmp_path / "d.csv", HEADER + "lab,g,90,5,0,force_N,11,1,\n" + "lab,g,0,5,0,force_N,23,1,\n")
    done = rsm_cli("calibrate", data, "--effects", "layer_area", "--store", tmp_path / "s.sqlite", cwd=tmp_path,
                   timeout=60)
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert "one group (g)" in done.stderr and "needs at least two" in done.stderr, done.stderr
    assert not (tmp_path / "s.sqlite").exists()


def test_params_out_never_replaces_a_file_it_did_not_write_nor_the_starting_parameters(tmp_path, rsm_cli):
    # --params-out used to be only checked writable: it replaced any file, even --params itself
    mine = write(tmp_path / "mine.toml", "stalk_length_mm = 19.3\n")
    for extra, message in ((["--params-out", mine], "exists and is not a parameter file rsm calibrate wrote; "
                                                    "pass --force"),
                           (["--params", mine, "--params-out", mine, "--force"], "must differ from --params")):
        done = rsm_cli("calibrate", MEASURED, "--store", tmp_path / "s.sqlite", *extra, cwd=tmp_path, timeout=60)
        assert done.returncode == 2 and done.stderr.count("\n") == 1 and message in done.stderr, done.stderr
        assert mine.read_text() == "stalk_length_mm = 19.3\n" and not (tmp_path / "s.sqlite").exists()


def test_an_unknown_setup_in_the_data_is_one_line_and_exit_2(tmp_path, rsm_cli):
    data = write(tmp_path / "d.csv", "source,group,setup,angle_deg,pull_mm_s,twist_rad_s,quantity,value\n"
                                     "lab,g,claw,0,5,0,force_N,23\n")
    done = rsm_cli("calibrate", data, "--store", tmp_path / "s.sqlite", "--relative-noise", "0.05", cwd=tmp_path)
    assert done.returncode == 2 and "unknown setup 'claw'" in done.stderr


@pytest.mark.slow
def test_a_calibration_with_the_solver_writes_its_outputs_and_a_rerun_solves_nothing(tmp_path, rsm_cli):
    data = write(tmp_path / "d.csv", HEADER + "lab,a,0,5,0,force_N,23.4,,\nlab,b,90,5,0,force_N,11.3,,\n")
    args = ["calibrate", data, "--effects", "stalk_hardening", "--relative-noise", "0.05", "--store",
            tmp_path / "s.sqlite", "--fidelity", "coarse", "--json", tmp_path / "c.json", "--report-dir",
            tmp_path / "rep", "--params-out", tmp_path / "cal.toml", "--design-setup", "chuck"]
    done = rsm_cli(*args, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    first = json.loads((tmp_path / "c.json").read_text())
    assert first["solves"]["solved"] > 0 and first["candidates"] == ["stalk_hardening"]
    assert {"effects_added", "ambiguous", "rejected", "residuals", "error_before", "error_after"} <= set(first)
    assert (tmp_path / "rep" / "calibrate.md").exists() and (tmp_path / "rep" / "calibrate_force_N_residuals.png").exists()
    assert "fruit_tilt_free = 0.0" in (tmp_path / "cal.toml").read_text()
    done = rsm_cli(*args, cwd=tmp_path)
    again = json.loads((tmp_path / "c.json").read_text())
    assert done.returncode == 0 and again["solves"]["solved"] == 0 and again["solves"]["reused"] > 0
    assert again["residuals"] == first["residuals"]
    # the calibrated parameter file is usable directly
    done = rsm_cli("solve", "--angle-deg", 60, "--pull-mm-s", 3, "--twist-rad-s", 2.115, "--fidelity", "coarse",
                   "--params", tmp_path / "cal.toml", cwd=tmp_path)
    assert done.returncode == 0, done.stderr


def test_a_scheduler_that_cannot_be_reached_leaves_no_calibration_store(tmp_path, monkeypatch, capsys):
    from rsm.cli import main

    monkeypatch.setattr("rsm.runs.executors.CONNECT_TIMEOUT_S", 0.5)
    store = tmp_path / "cal.sqlite"
    code = main(["calibrate", str(MEASURED), "--scheduler", "tcp://127.0.0.1:1", "--store", str(store)])
    assert code == 2
    assert capsys.readouterr().err.startswith("rsm calibrate: error: could not connect to the Dask scheduler")
    assert not store.exists()
