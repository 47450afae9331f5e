"""Hostile inputs found by a probe of every command (session 21): each ends with exit 2 and one line
naming the problem, before any work and with no file created or changed; where the input is
legitimate (a spreadsheet's CR line endings) it is read like any other.

Outputs: no command writes over one of its own inputs (not even with --force), no two outputs of
one command name the same file, only --json takes '-' for stdout, and a report's --name stays a
file name inside --report-dir."""
import json
import signal
import time

import pytest

from hostile_support import run_main, tree
from rsm.reference import reference_path
from test_hostile_input import FACTORS, _check, _fit_json, _table, _warm_imports  # noqa: F401 - a fixture

MEASURED = reference_path("measured.csv")
FIT = ["--factors", FACTORS, "--response", "force_N"]


def _check_argument(tmp_path, argv, expected):
    """An argparse refusal: exit 2, argparse's usage and then one error line with ``expected``, no
    traceback, nothing created or changed."""
    before = tree(tmp_path)
    res = run_main(argv)
    assert res.code == 2 and res.exception is None and "Traceback" not in res.err, res.err
    assert expected in res.err_lines[-1], res.err_lines[-1]
    assert tree(tmp_path) == before


# ---------------------------------------------------------------- reading

def test_a_csv_with_bare_cr_line_endings_fits_as_the_same_data(tmp_path):
    lf = _table(tmp_path, "lf.csv")
    cr = tmp_path / "cr.csv"
    cr.write_bytes(lf.read_bytes().replace(b"\n", b"\r"))   # Excel's "CSV (Macintosh)"
    fits = []
    for data in (lf, cr):
        out = tmp_path / f"{data.stem}.json"
        res = run_main(["fit", data, *FIT, "--json", out, "-q"])
        assert res.code == 0 and res.exception is None, res.err
        fits.append(json.loads(out.read_text())["responses"]["force_N"]["coefficients"])
    assert fits[0] == fits[1]


@pytest.mark.parametrize("command", ["fit", "run", "calibrate"])
def test_a_header_cell_beyond_the_csv_field_limit_is_one_line(tmp_path, command):
    data = _table(tmp_path, "big.csv")
    lines = data.read_text().splitlines()
    lines = [lines[0] + ',"' + "h" * 200_000 + '"'] + [line + ",1" for line in lines[1:]]
    data.write_text("\n".join(lines) + "\n")
    argv = {"fit": ["fit", data, *FIT],
            "run": ["run", data, "-o", tmp_path / "out" / "r.csv"],
            "calibrate": ["calibrate", data, "--store", tmp_path / "out" / "s.sqlite"]}[command]
    line = _check(tmp_path, argv, "is not a readable CSV (line 1: field larger than field limit")
    assert len(line) < 300


def test_design_augment_of_a_folder_or_a_repeated_column_is_one_line(tmp_path):
    (tmp_path / "folder").mkdir()
    dup = tmp_path / "dup.csv"
    dup.write_text("run,angle_deg,pull_mm_s,twist_rad_s,angle_deg\n1,0,0,0,90\n2,90,10,3,0\n")
    factors = ["--factor", "angle_deg:0:90", "--factor", "pull_mm_s:0:10", "--factor", "twist_rad_s:0:3"]
    for augment, expected in ((tmp_path / "folder", "is a folder, not a file"),
                              (dup, "repeats the column name 'angle_deg'")):
        _check(tmp_path, ["design", "--type", "optimal", "--augment", augment, "--runs", "3",
                          "-o", tmp_path / "out" / "a.csv", *factors], expected)


def test_design_augment_keeps_text_run_labels(tmp_path):
    existing = tmp_path / "existing.csv"
    existing.write_text("run,angle_deg,pull_mm_s,twist_rad_s\nA1,0,0,0\nA2,90,10,3\nA3,45,5,1.5\n"
                        "A4,0,10,3\nA5,90,0,0\n")
    out = tmp_path / "a.csv"
    res = run_main(["design", "--type", "optimal", "--augment", existing, "--runs", "12", "-o", out,
                    "--factor", "angle_deg:0:90", "--factor", "pull_mm_s:0:10", "--factor", "twist_rad_s:0:3"])
    assert res.code == 0 and res.exception is None, res.err
    assert [line.split(",")[0] for line in out.read_text().splitlines()[1:6]] == ["A1", "A2", "A3", "A4", "A5"]


def test_validate_runs_with_an_infinite_force_is_refused_not_counted_missing(tmp_path):
    runs = _table(tmp_path, "runs.csv")
    text = runs.read_text().splitlines()
    cells = text[3].split(",")
    cells[text[0].split(",").index("force_N")] = "inf"
    text[3] = ",".join(cells)
    runs.write_text("\n".join(text) + "\n")
    _check(tmp_path, ["validate", "--runs", runs, "--no-sensitivity", "-o", tmp_path / "out" / "v.json"],
           "column 'force_N' row 3: 'inf' is not a finite number")


def test_a_validation_step_finer_than_a_tenth_of_a_degree_is_one_line(tmp_path):
    _check_argument(tmp_path, ["validate", "--angle-step", "1e-9", "-o", tmp_path / "out" / "v.json"],
                    "'1e-9' must be between 0.1 and 90")


def test_a_cell_of_a_hundred_thousand_characters_is_quoted_short(tmp_path):
    data = _table(tmp_path, "long.csv", note="x" * 100_000)
    line = _check(tmp_path, ["fit", data, "--factors", FACTORS, "--response", "note"],
                  "... (100,000 characters) is not a finite number")
    assert len(line) < 200


def test_a_speed_just_above_its_limit_is_shown_with_its_digits(tmp_path):
    _check(tmp_path, ["solve", "--angle-deg", "0", "--pull-mm-s", "1000.0001", "--twist-rad-s", "0"],
           "pull_mm_s = 1000.0001 is above the limit of 1000 mm/s")


# ---------------------------------------------------------------- calibrate: numbers a double cannot weigh

@pytest.mark.parametrize("row, expected", [
    ("lab,g,0,5,0,force_N,1e308,1,", "line 3: force_N = 1e+308 is out of range (at most 1e+12 N"),
    ("lab,g,0,5,0,time_s,2e12,,", "line 3: time_s = 2e+12 is out of range (at most 1e+12 s"),
    ("lab,g,0,5,0,force_N,20,1e-320,", "line 3: the standard error 1e-320 N (from its sd and n) is below 1e-12 N"),
    ("lab,g,0,5,0,force_N,1e-300,,", "line 3: the standard error 5e-302 N (from its value and the relative "
                                     "noise) is below 1e-12 N"),
])
def test_calibrate_refuses_a_value_or_standard_error_a_unit_slip_away_before_any_solve(tmp_path, row, expected):
    data = tmp_path / "m.csv"
    data.write_text("source,group,angle_deg,pull_mm_s,twist_rad_s,quantity,value,sd,n\n"
                    "lab,h,90,5,0,force_N,11,1,\n" + row + "\n")
    _check(tmp_path, ["calibrate", data, "--relative-noise", "0.05", "--store", tmp_path / "out" / "s.sqlite"],
           expected)


def test_calibrate_refuses_a_relative_noise_given_as_a_percentage(tmp_path):
    _check_argument(tmp_path, ["calibrate", MEASURED, "--relative-noise", "1e308",
                               "--store", tmp_path / "out" / "s.sqlite"],
                    "'1e308' must be a fraction in (0, 1] (0.05 for 5%)")


# ---------------------------------------------------------------- small options

def test_an_empty_name_in_factors_is_one_line(tmp_path):
    data = _table(tmp_path)
    _check(tmp_path, ["fit", data, "--factors", "angle_deg,,pull_mm_s", "--response", "force_N"],
           "--factors has an empty name: 'angle_deg,,pull_mm_s'")


@pytest.mark.parametrize("text, expected", [
    ("[factors.angle_deg]\nlow = 0\nhigh = 90\nbogus = 3\n", "factor angle_deg has unknown key 'bogus'"),
    ("[factors.angle_deg]\nlow = 0\nhigh = 90\n[factor.pull_mm_s]\nlow = 0\nhigh = 10\n",
     "unknown table or key 'factor'"),
])
def test_a_factor_file_with_an_unknown_key_or_table_is_one_line(tmp_path, text, expected):
    toml = tmp_path / "f.toml"
    toml.write_text(text)
    _check(tmp_path, ["design", "--type", "full-factorial", "--factors-file", toml, "-o", tmp_path / "out" / "d.csv"],
           expected)


def test_solve_with_a_param_given_twice_is_one_line(tmp_path):
    _check(tmp_path, ["solve", "--angle-deg", "0", "--pull-mm-s", "5", "--twist-rad-s", "0",
                      "--param", "viscosity_s=1e-4", "--param", "viscosity_s=1e-3"],
           "--param viscosity_s is given twice")


@pytest.mark.parametrize("option", [["--seed", "1"], ["--center", "3"], ["--replicates", "2"]])
def test_a_preset_design_refuses_options_it_would_ignore(tmp_path, option):
    _check(tmp_path, ["design", "--preset", "bao2024", *option, "-o", tmp_path / "d.csv"],
           f"--preset bao2024 is the published design as printed; {option[0]} does not apply to it")


def test_a_timer_shorter_than_starting_it_still_stops_and_is_turned_off():
    from rsm.cli.commands.solve import _time_limit, _Timeout

    handler = signal.getsignal(signal.SIGALRM)
    for seconds in (1e-9, 1e-7, 1e-6):
        with pytest.raises(_Timeout):
            with _time_limit(seconds):
                time.sleep(1.0)
        assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
        assert signal.getsignal(signal.SIGALRM) is handler


def test_a_lognormal_wider_than_a_double_can_square_still_draws():
    import numpy as np

    from rsm.population.distributions import make

    dist = make({"dist": "lognormal", "mean": 1.0, "sd": 1e200}, "test")
    assert np.isfinite(dist.ppf(np.array([0.1, 0.5, 0.9]), {})).all()


# ---------------------------------------------------------------- outputs

@pytest.mark.parametrize("argv, expected", [
    (["run", "{data}", "-o", "r.csv", "--json", "r.csv", "--force"], "-o and --json name the same file r.csv"),
    (["solve", "--angle-deg", "0", "--pull-mm-s", "5", "--twist-rad-s", "0", "--json", "p.png", "--plot", "p.png"],
     "--json and --plot name the same file p.png"),
    (["design", "--preset", "bao2024", "-o", "d.csv", "--json", "d.factors.json"],
     "the sidecar of -o and --json name the same file d.factors.json"),
    (["optimise", "{fit}", "--goal", "force_N=min:5:30", "-o", "o.md", "--plot", "o.md"],
     "-o and --plot name the same file o.md"),
    (["validate", "-o", "v.json", "--json", "v.md"], "its Markdown and --json name the same file v.md"),
    (["calibrate", "{measured}", "--json", "s.sqlite", "--store", "s.sqlite"],
     "--json and --store name the same file s.sqlite"),
])
def test_two_outputs_of_one_command_on_one_path_are_refused_before_any_work(tmp_path, monkeypatch, argv, expected):
    (tmp_path / "in").mkdir()
    paths = {"data": _table(tmp_path / "in"), "fit": _fit_json(tmp_path / "in"), "measured": MEASURED}
    monkeypatch.chdir(tmp_path)
    _check(tmp_path, [a.format(**paths) if a.startswith("{") else a for a in argv], expected)


@pytest.mark.parametrize("argv, expected", [
    (["fit", "{data}", *FIT, "--json", "{data}", "--force"], "--json {data} must differ from DATA"),
    (["diagnose", "{data}", *FIT, "--json", "{data}", "--force"], "--json {data} must differ from DATA"),
    (["optimise", "{fit}", "--goal", "force_N=min:5:30", "--json", "{fit}", "--force"],
     "--json {fit} must differ from FIT_JSON"),
    (["run", "{data}", "-o", "{data}", "--force"], "-o {data} must differ from DESIGN"),
    (["run", "{data}", "-o", "r.csv", "--store", "{data}"], "--store {data} must differ from DESIGN"),
])
def test_no_output_overwrites_an_input_even_with_force(tmp_path, monkeypatch, argv, expected):
    (tmp_path / "in").mkdir()
    paths = {"data": str(_table(tmp_path / "in")), "fit": str(_fit_json(tmp_path / "in"))}
    monkeypatch.chdir(tmp_path)
    fill = [a.format(**paths) for a in argv]
    _check(tmp_path, fill, expected.format(**paths) + ": an input is never overwritten")


def test_only_json_writes_to_stdout(tmp_path):
    (tmp_path / "in").mkdir()
    fit = _fit_json(tmp_path / "in")
    _check(tmp_path, ["optimise", fit, "--goal", "force_N=min:5:30", "-o", "-"],
           "-o -: only --json writes to stdout ('-'); give -o a file path")


@pytest.mark.parametrize("name", ["../../escape", "", ".hidden", "sub/dir"])
def test_a_report_name_is_a_file_name_inside_the_report_dir(tmp_path, name):
    data = _table(tmp_path)
    _check_argument(tmp_path, ["fit", data, *FIT, "--report-dir", tmp_path / "reports", "--name", name],
                    f"argument --name: {name!r} must be a plain file name")


def test_report_says_a_folder_stands_where_a_study_file_should_be(tmp_path):
    (tmp_path / "reports" / "diagnose.json").mkdir(parents=True)
    res = run_main(["report", "--study", tmp_path, "-o", tmp_path / "out" / "index.html", "--no-figures"])
    assert res.code == 0 and res.exception is None, res.err
    assert "missing diagnose: reports/diagnose.json (a folder, not a file)" in res.err


@pytest.mark.parametrize("kind, option, expected", [
    ("full-factorial", ["--generator", "a b ab"], "--generator is an option of --type fractional-factorial, "
                                                  "not of --type full-factorial"),
    ("ccd", ["--levels", "3"], "--levels is an option of --type full-factorial, not of --type ccd"),
    ("box-behnken", ["--samples", "5"], "--samples is an option of --type lhs, not of --type box-behnken"),
    ("full-factorial", ["--criterion", "maximin"], "--criterion applies to --type lhs or optimal, not to full-factorial"),
])
def test_a_design_option_of_another_type_is_refused_not_ignored(tmp_path, kind, option, expected):
    _check(tmp_path, ["design", "--type", kind, "--factor", "a:0:1", "--factor", "b:0:1", "--factor", "c:0:1",
                      *option, "-o", tmp_path / "d.csv"], expected)


# ---------------------------------------------------------------- second probe: sidecars, interrupts, paths

def test_a_sidecar_beside_o_that_rsm_did_not_write_needs_force(tmp_path):
    mine = tmp_path / "d.factors.json"
    mine.write_text('{"note": "my own notes"}\n')
    _check(tmp_path, ["design", "--preset", "bao2024", "-o", tmp_path / "d.csv"],
           f"{mine} exists and is not a factor sidecar rsm wrote; pass --force to replace it")
    res = run_main(["design", "--preset", "bao2024", "-o", tmp_path / "d.csv", "--force"])
    assert res.code == 0, res.err
    res = run_main(["design", "--preset", "bao2024", "-o", tmp_path / "d.csv", "--force"])   # a rerun: ours now
    assert res.code == 0 and json.loads(mine.read_text())["factors"]


def test_a_sidecar_hard_linked_to_the_design_is_replaced_not_written_through(tmp_path):
    import os

    design = tmp_path / "design.csv"
    assert run_main(["design", "--preset", "bao2024", "-o", design]).code == 0
    before = design.read_bytes()
    os.link(design, tmp_path / "copy.factors.json")
    res = run_main(["design", "--preset", "bao2024", "-o", tmp_path / "copy.csv", "--force"])
    assert res.code == 0, res.err
    assert design.read_bytes() == before


def test_a_store_interrupted_inside_begin_is_left_without_a_transaction(tmp_path):
    from rsm.runs.store import RunStore

    store = RunStore(tmp_path / "s.sqlite")
    real = store._db

    class InterruptedAfterBegin:   # Ctrl-C lands after SQLite began the transaction
        def execute(self, sql, *args):
            result = real.execute(sql, *args)
            if sql == "BEGIN IMMEDIATE":
                raise KeyboardInterrupt
            return result

        def __getattr__(self, name):
            return getattr(real, name)

    store._db = InterruptedAfterBegin()  # the real connection's execute cannot be patched
    with pytest.raises(KeyboardInterrupt):
        store.release()
    store._db = real
    assert not real.in_transaction
    store.release()   # the campaign's finally: no "cannot start a transaction within a transaction"
    store.close()


def test_solver_hosts_run_in_a_session_of_their_own(tmp_path):
    import os

    from rsm.runs.host import SolverHost

    host = SolverHost("doubles.fake_solver:simulate", "doubles.fake_solver:load_params")
    host.start()
    try:   # a terminal's Ctrl-C reaches the dispatcher's process group only
        assert os.getsid(host.proc.pid) == host.proc.pid != os.getsid(0)
    finally:
        host.kill()


@pytest.mark.parametrize("argv", [
    ["design", "--preset", "bao2024", "-o", "{long}.csv"],
    ["run", "{design}", "-o", "{long}.csv"],
    ["run", "{design}", "-o", "r.csv", "--store", "{long}.sqlite"],
    ["run", "{long}.csv", "-o", "r.csv"],
    ["solve", "--angle-deg", "0", "--pull-mm-s", "5", "--twist-rad-s", "0", "--json", "{long}.json"],
])
def test_a_file_name_too_long_for_the_system_is_one_line(tmp_path, monkeypatch, argv):
    (tmp_path / "in").mkdir()
    design = tmp_path / "in" / "d.csv"
    assert run_main(["design", "--preset", "bao2024", "-o", design]).code == 0
    monkeypatch.chdir(tmp_path)
    line = _check(tmp_path, [a.format(long="a" * 300, design=design) for a in argv], "File name too long")
    assert "Traceback" not in line


def test_a_shared_compile_cache_folder_others_can_write_or_a_link_is_not_used(tmp_path):
    from solver.kernels import _private_folder

    fresh = tmp_path / "fresh"
    assert _private_folder(str(fresh)) and (fresh.stat().st_mode & 0o777) == 0o700
    open_to_all = tmp_path / "open"
    open_to_all.mkdir()
    open_to_all.chmod(0o777)
    assert not _private_folder(str(open_to_all))
    (tmp_path / "elsewhere").mkdir(mode=0o700)
    (tmp_path / "link").symlink_to(tmp_path / "elsewhere")
    assert not _private_folder(str(tmp_path / "link"))


def test_an_output_hard_linked_to_an_input_is_refused(tmp_path):
    import os

    data = _table(tmp_path)
    os.link(data, tmp_path / "fit.json")
    _check(tmp_path, ["fit", data, *FIT, "--json", tmp_path / "fit.json", "--force"],
           "must differ from DATA: an input is never overwritten")


# ---------------------------------------------------------------- third probe (session 22)

HUGE = int("1" + "0" * 400)   # TOML and JSON read these digits as an exact int that no float holds


def test_an_integer_no_float_holds_in_a_parameter_file_is_one_short_line(tmp_path):
    params = tmp_path / "p.toml"
    params.write_text(f"stalk_length_mm = {HUGE}\n")
    line = _check(tmp_path, ["solve", "--angle-deg", "60", "--pull-mm-s", "5", "--twist-rad-s", "0",
                             "--params", params], "stalk_length_mm = 1000")
    assert "is not a finite number" in line and "(401 characters)" in line and len(line) < 300


def test_an_integer_no_float_holds_in_a_factor_sidecar_is_one_line(tmp_path):
    data = _table(tmp_path, "d.csv")
    factors = [{"name": "angle_deg", "low": 0, "high": HUGE}, {"name": "pull_mm_s", "low": 0, "high": 10},
               {"name": "twist_rad_s", "low": 0, "high": 3.14}]
    (tmp_path / "d.factors.json").write_text(json.dumps({"factors": factors}))
    _check(tmp_path, ["fit", data, *FIT], "factor angle_deg high: 1000")


def test_residual_degrees_of_freedom_no_float_counts_are_refused_in_a_fit_file(tmp_path):
    fit = _fit_json(tmp_path)
    doc = json.loads(fit.read_text())
    doc["responses"]["force_N"]["model"]["df_resid"] = HUGE
    fit.write_text(json.dumps(doc))
    _check(tmp_path, ["optimise", fit, "--goal", "force_N=min:5:15"], "df_resid must be a whole number 0-")


def test_a_point_beyond_any_factor_range_is_refused_not_evaluated_to_inf(tmp_path):
    fit = _fit_json(tmp_path)
    _check(tmp_path, ["optimise", fit, "--goal", "force_N=min:5:15", "--at", "angle_deg=1e300,pull_mm_s=5,twist_rad_s=1"],
           "point angle_deg = 1e+300 reaches beyond +-1e+15")


def test_a_response_that_varies_only_by_round_off_has_nothing_to_fit(tmp_path):
    data = _table(tmp_path, "flat.csv", force_N=[5.0, 5.000000000000001] * 18)
    for command in ("fit", "diagnose"):
        _check(tmp_path, [command, data, *FIT], "response 'force_N' varies only in its last digits (from 5.0 to "
                                                "5.000000000000001")


def test_a_response_that_varies_at_a_millionth_of_its_size_still_fits(tmp_path):
    data = _table(tmp_path, "fine.csv", force_N=[5.0 + 5e-6 * (i % 7) for i in range(36)])
    res = run_main(["fit", data, *FIT, "--json", tmp_path / "f.json", "-q"])
    assert res.code == 0, res.err


@pytest.mark.parametrize("argv, typo", [
    (["calibrate", MEASURED, "--setup", "chuck"], "--setup chuck"),      # calibrate has --setups, not --setup
    (["validate", "--param", "newton_tol=1e-8"], "--param newton_tol=1e-8"),  # validate has --params only
])
def test_an_option_is_never_read_as_the_abbreviation_of_another(tmp_path, argv, typo):
    _check_argument(tmp_path, argv, f"unrecognized arguments: {typo}")


def test_a_semicolon_separated_csv_is_told_to_be_saved_with_commas(tmp_path):
    data = tmp_path / "semi.csv"
    data.write_text("angle_deg;pull_mm_s;twist_rad_s;force_N\n0;1;2;3\n10;2;1;4\n")
    _check(tmp_path, ["fit", data, *FIT], "one column whose name holds ';' or tabs: save it as comma-separated CSV")


def test_an_unknown_design_setup_is_named_by_its_own_option(tmp_path):
    _check(tmp_path, ["calibrate", MEASURED, "--design-setup", "nope", "--params-out", tmp_path / "c.toml",
                      "--store", tmp_path / "s.sqlite"], "--design-setup nope: no such setup")


def test_a_fit_given_to_augment_is_named_as_the_output_of_rsm_fit(tmp_path):
    fit = _fit_json(tmp_path)
    _check(tmp_path, ["augment", fit, "--runs", "4", "-o", tmp_path / "next.csv"],
           "is not a diagnosis written by 'rsm diagnose --json': it is the output of 'rsm fit'")
