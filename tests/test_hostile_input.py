"""Issue 17: each hostile input that once hung, crashed, changed a refused file or exited 0 with
nonsense now ends with exit 2 and one line naming the problem, with no traceback, no file created
or changed (the whole working folder is hashed before and after), in under 5 s."""
import json
import signal
import sqlite3

import pytest

from doubles.harness import FAKE, write_design
from hostile_support import one_line_error, run_main, tree
from rsm.reference import read_table

FACTORS = "angle_deg,pull_mm_s,twist_rad_s"
TABLE6 = read_table("table6_runs.csv").drop(columns=["order"])


@pytest.fixture(scope="module", autouse=True)
def _warm_imports():
    """Import the heavy libraries once, so the 5 s bound measures each command, not numpy's import."""
    import rsm.diagnose.core  # noqa: F401
    import rsm.fit  # noqa: F401
    import rsm.optimise  # noqa: F401
    import solver  # noqa: F401


def _table(tmp_path, name="data.csv", **columns):
    df = TABLE6.copy()
    for k, v in columns.items():
        df[k] = v
    path = tmp_path / name
    df.to_csv(path, index=False)
    return path


def _fit_json(tmp_path):
    data = _table(tmp_path, "fit_data.csv")
    out = tmp_path / "fit.json"
    res = run_main(["fit", data, "--factors", FACTORS, "--response", "force_N", "--json", out, "-q"])
    assert res.code == 0, res.err
    return out


def _check(tmp_path, argv, expected):
    """Run ``argv``; assert exit 2, one line of ours containing ``expected``, nothing changed, < 5 s."""
    before = tree(tmp_path)
    res = run_main(argv)
    problem = one_line_error(res, argv[0])
    assert problem is None, problem
    assert expected in res.err_lines[0], res.err_lines[0]
    assert "np.float64" not in res.err
    assert tree(tmp_path) == before, "a file or folder was created or changed"
    assert res.seconds < 5.0, f"took {res.seconds:.1f} s"
    return res.err_lines[0]


# ---------------------------------------------------------------- hangs: the solver's work is bounded

@pytest.mark.parametrize("pull, twist, expected", [("1e300", "0", "pull_mm_s = 1e+300 is above the limit of 1000"),
                                                   ("1e12", "0", "pull_mm_s = 1e+12 is above the limit"),
                                                   ("1e6", "0", "pull_mm_s = 1e+06 is above the limit"),
                                                   ("5", "1e6", "twist_rad_s = 1e+06 is above the limit of 1000")])
def test_solve_with_an_absurd_speed_is_refused_with_the_limit(tmp_path, pull, twist, expected):
    _check(tmp_path, ["solve", "--fidelity", "coarse", "--angle-deg", "60", "--pull-mm-s", pull,
                      "--twist-rad-s", twist, "--json", tmp_path / "out" / "r.json"], expected)


def test_solve_whose_parameters_make_the_steps_tiny_stops_at_its_timeout_and_says_so(tmp_path):
    out = tmp_path / "r.json"
    res = run_main(["solve", "--fidelity", "coarse", "--angle-deg", "60", "--pull-mm-s", "5", "--twist-rad-s", "0",
                    "--param", "step_scale=1e-6", "--timeout-s", "1", "--json", out])
    assert res.code == 1 and res.exception is None, res.err
    data = json.loads(out.read_text())
    assert data["status"] == "timeout" and "exceeded --timeout-s 1 s" in data["reason"]
    assert res.seconds < 5.0


def test_a_timeout_swallowed_where_it_lands_still_stops_the_solve():
    # CI once saw the alarm land in llvmlite's ObjectRef.__del__, which Python reports as "ignored"
    # and carries on from: the run then ran past its limit and ended as failed, not timeout
    import time

    from rsm.cli.commands.solve import _time_limit, _Timeout

    def swallow_once():
        try:
            time.sleep(2.0)
        except _Timeout:
            pass                       # as a finaliser does

    handler, t0 = signal.getsignal(signal.SIGALRM), time.perf_counter()
    with pytest.raises(_Timeout):      # the next alarm stops the body
        with _time_limit(0.05):
            swallow_once()
            time.sleep(2.0)
    with pytest.raises(_Timeout):      # a body that ends after a swallowed alarm still timed out
        with _time_limit(0.05):
            swallow_once()
    assert time.perf_counter() - t0 < 1.0
    assert signal.getsignal(signal.SIGALRM) is handler and signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
    with _time_limit(5.0):             # a body within its limit is left alone
        time.sleep(0.01)
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)


def test_a_callers_own_alarm_goes_on_after_the_solves_time_limit():
    import time

    from rsm.cli.commands.solve import _time_limit

    fired = []
    old = signal.signal(signal.SIGALRM, lambda signum, frame: fired.append(time.monotonic()))
    try:
        t0 = time.monotonic()
        signal.setitimer(signal.ITIMER_REAL, 0.3)
        with _time_limit(5.0):
            time.sleep(0.1)
        left = signal.getitimer(signal.ITIMER_REAL)[0]
        assert 0.1 < left <= 0.2 + 1e-3          # the caller's alarm, re-armed with what it had left
        while not fired and time.monotonic() - t0 < 2.0:
            time.sleep(0.01)
        assert fired and 0.25 < fired[0] - t0 < 0.6
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def test_run_of_a_design_with_an_absurd_speed_is_refused_before_any_run(tmp_path):
    design = write_design(tmp_path / "d.csv", [(1, 60, 5, 0), (2, 60, "1e300", 0)])
    _check(tmp_path, ["run", design, "-o", tmp_path / "out" / "r.csv", "--solver", FAKE, "--workers", "1"],
           "line 3: pull_mm_s = 1e+300 is above the limit of 1000 mm/s")


def test_run_has_a_default_per_run_timeout_that_can_be_changed_or_disabled():
    from rsm.cli import build_parser
    from rsm.cli.commands.run import DEFAULT_TIMEOUT_S

    parse = build_parser().parse_args
    assert parse(["run", "d.csv", "-o", "r.csv"]).timeout_s == DEFAULT_TIMEOUT_S == 600.0
    assert parse(["solve", "--angle-deg", "0", "--pull-mm-s", "1", "--twist-rad-s", "0"]).timeout_s == 600.0
    assert parse(["run", "d.csv", "-o", "r.csv", "--timeout-s", "2.5"]).timeout_s == 2.5
    assert parse(["run", "d.csv", "-o", "r.csv", "--timeout-s", "none"]).timeout_s is None
    assert parse(["run", "d.csv", "-o", "r.csv", "--timeout-s", "None"]).timeout_s is None


def test_run_reports_the_default_timeout_it_applied(tmp_path):
    design = write_design(tmp_path / "d.csv", [(1, 60, 5, 0)])
    res = run_main(["run", design, "-o", tmp_path / "r.csv", "--solver", FAKE, "--workers", "1",
                    "--json", tmp_path / "s.json"])
    assert res.code == 0, res.err
    assert json.loads((tmp_path / "s.json").read_text())["timeout_s"] == 600.0


# ---------------------------------------------------------------- refused stores stay untouched

def _foreign_store(path, wal=False, version=0):
    db = sqlite3.connect(path)
    if wal:
        db.execute("PRAGMA journal_mode = WAL")
    db.execute("CREATE TABLE runs (a, b)")
    db.execute("INSERT INTO runs VALUES (1, 2)")
    if version:
        db.execute(f"PRAGMA user_version = {version}")
    db.commit()
    db.close()
    return path


@pytest.mark.parametrize("wal", [False, True], ids=["rollback-journal", "wal"])
def test_a_store_of_another_program_is_refused_and_left_byte_for_byte(tmp_path, wal):
    store = _foreign_store(tmp_path / "theirs.sqlite", wal=wal)
    design = write_design(tmp_path / "d.csv", [(1, 60, 5, 0)])
    line = _check(tmp_path, ["run", design, "-o", tmp_path / "out" / "r.csv", "--store", store, "--solver", FAKE,
                             "--workers", "1"], "is not an rsm run store")
    assert "tables: runs" in line


def test_a_store_of_a_newer_schema_is_refused_without_touching_its_header(tmp_path):
    from rsm.runs.store import RunStore
    store = tmp_path / "newer.sqlite"
    RunStore(store).close()
    db = sqlite3.connect(store)
    db.execute("PRAGMA journal_mode = DELETE")  # a rollback-journal header: WAL mode would rewrite it
    db.execute("PRAGMA user_version = 99")
    db.commit()
    db.close()
    design = write_design(tmp_path / "d.csv", [(1, 60, 5, 0)])
    _check(tmp_path, ["run", design, "-o", tmp_path / "r.csv", "--store", store, "--solver", FAKE, "--workers", "1"],
           "schema version 99; this rsm knows 3")


def test_a_store_that_is_not_sqlite_is_refused(tmp_path):
    store = tmp_path / "notes.sqlite"
    store.write_text("my notes\n")
    design = write_design(tmp_path / "d.csv", [(1, 60, 5, 0)])
    _check(tmp_path, ["run", design, "-o", tmp_path / "r.csv", "--store", store, "--solver", FAKE],
           "is not an SQLite file")


# ---------------------------------------------------------------- fit: tracebacks and silent nonsense

def _fit(tmp_path, data, *extra):
    return ["fit", data, "--factors", FACTORS, "--response", "force_N", "--json", tmp_path / "out" / "fit.json",
            "-q", *extra]


def test_fit_of_a_constant_response_is_bad_input(tmp_path):
    data = _table(tmp_path, force_N=5.0)
    _check(tmp_path, _fit(tmp_path, data), "response 'force_N' has no variation (all runs at 5)")


def test_fit_of_a_response_near_1e300_is_bad_input(tmp_path):
    data = _table(tmp_path, force_N=TABLE6["force_N"] * 1e299)
    _check(tmp_path, _fit(tmp_path, data), "too large to square in floating point")


def test_fit_of_a_folder_as_data_file_is_one_line(tmp_path):
    (tmp_path / "data.csv").mkdir()
    _check(tmp_path, _fit(tmp_path, tmp_path / "data.csv"), "data.csv is a folder, not a file")


def test_fit_with_a_folder_as_factor_sidecar_is_one_line(tmp_path):
    data = _table(tmp_path)
    (tmp_path / "data.factors.json").mkdir()
    _check(tmp_path, _fit(tmp_path, data), "factor sidecar")


def test_fit_of_a_file_with_a_repeated_column_name_is_refused(tmp_path):
    data = tmp_path / "rep.csv"
    TABLE6.assign(extra=TABLE6["force_N"]).to_csv(data, index=False)
    data.write_text(data.read_text().replace(",extra", ",force_N", 1))
    _check(tmp_path, _fit(tmp_path, data), "repeats the column name 'force_N'")


@pytest.mark.parametrize("tail", [",", ",7", ",seven"])
def test_rows_with_more_cells_than_the_header_are_refused_not_read_as_an_index(tmp_path, tail):
    # pandas makes the first cells the index when every row is longer than the header: the columns
    # shift by one and a factor reads another column's numbers (found by the CLI fuzz tests)
    data = tmp_path / "long.csv"
    TABLE6.to_csv(data, index=False)
    head, *rows = data.read_text().splitlines()
    data.write_text("\n".join([head] + [r + tail for r in rows]) + "\n")
    for argv in (_fit(tmp_path, data), _diagnose(tmp_path, data)):
        _check(tmp_path, argv, f"line 2 has more cells than the header has columns ({head.count(',') + 1})")


@pytest.mark.parametrize("cell, shown", [("n/a", "'n/a'"), ("", "an empty cell"), ("NaN", "'NaN'")])
def test_a_bad_cell_is_reported_by_its_text(tmp_path, cell, shown):
    df = TABLE6.astype({"force_N": object})
    df.loc[3, "force_N"] = cell
    df.to_csv(tmp_path / "data.csv", index=False)
    _check(tmp_path, _fit(tmp_path, tmp_path / "data.csv"), f"column 'force_N' row 4: {shown} is not a finite number")


def test_fit_with_a_new_report_dir_checks_the_data_before_creating_folders(tmp_path):
    data = _table(tmp_path, force_N=1.0)
    _check(tmp_path, _fit(tmp_path, data, "--report-dir", tmp_path / "new" / "dir"), "has no variation")


# ---------------------------------------------------------------- optimise: schema, nesting, constraints

def _optimise(fit, *extra):
    return ["optimise", fit, "--goal", "force_N=min:0:30", "--no-plot", *extra]


def test_optimise_of_a_folder_is_one_line(tmp_path):
    (tmp_path / "fit.json").mkdir()
    _check(tmp_path, _optimise(tmp_path / "fit.json"), "fit file")


def test_solve_does_not_replace_an_image_it_did_not_write_but_replaces_its_own(tmp_path):
    mine = tmp_path / "photo.png"
    mine.write_bytes(b"\x89PNG not ours")
    solve = ["solve", "--angle-deg", "60", "--pull-mm-s", "5", "--twist-rad-s", "0", "--fidelity", "coarse", "--plot"]
    _check(tmp_path, [*solve, mine], "photo.png exists and is not a figure rsm wrote")
    ours = tmp_path / "history.png"
    assert run_main([*solve, ours]).code == 0
    assert run_main([*solve, ours]).code == 0  # a rerun replaces its own figure
    assert run_main([*solve, mine, "--force"]).code == 0 and mine.read_bytes().startswith(b"\x89PNG\r\n")


def test_optimise_does_not_replace_a_markdown_file_it_did_not_write(tmp_path):
    fit = _fit_json(tmp_path)
    notes = tmp_path / "notes.md"
    notes.write_text("my notes\n")
    _check(tmp_path, _optimise(fit, "-o", notes), "notes.md exists and is not an earlier rsm optimise report")


def test_optimise_replaces_its_own_earlier_markdown_and_any_file_with_force(tmp_path):
    fit = _fit_json(tmp_path)
    report = tmp_path / "optimise.md"
    assert run_main(_optimise(fit, "-o", report, "-q")).code == 0
    assert run_main(_optimise(fit, "-o", report, "-q")).code == 0  # a rerun replaces its own report
    notes = tmp_path / "notes.md"
    notes.write_text("my notes\n")
    assert run_main(_optimise(fit, "-o", notes, "--force", "-q")).code == 0
    assert notes.read_text().startswith("# Desirability optimisation")


def test_optimise_of_a_fit_whose_responses_is_a_list_is_refused(tmp_path):
    fit = _fit_json(tmp_path)
    data = json.loads(fit.read_text())
    data["responses"] = list(data["responses"].values())
    fit.write_text(json.dumps(data))
    _check(tmp_path, _optimise(fit), "responses must be an object, not a list")


def test_optimise_of_json_nested_200000_levels_is_refused(tmp_path):
    fit = tmp_path / "deep.json"
    fit.write_text("[" * 200_000 + "]" * 200_000)
    _check(tmp_path, _optimise(fit), "nests 200000 levels deep; at most 64")


def test_optimise_of_a_fit_with_nan_coefficients_is_refused(tmp_path):
    fit = _fit_json(tmp_path)
    data = json.loads(fit.read_text())
    model = data["responses"]["force_N"]["model"]
    model["coef_coded"] = [float("nan")] * len(model["coef_coded"])
    fit.write_text(json.dumps(data))  # json writes NaN, which Python's reader accepts
    _check(tmp_path, _optimise(fit), "coef_coded[0] = nan is not a finite number")


def test_a_constraint_coefficient_of_1e999_is_refused(tmp_path):
    fit = _fit_json(tmp_path)
    _check(tmp_path, _optimise(fit, "--constraint", "1e999*pull_mm_s <= 5"), "the number 1e999 is too large")


@pytest.mark.parametrize("depth, expected", [(3000, "too long"), (60, "more than 50 levels deep")])
def test_deeply_nested_constraint_parentheses_are_refused(tmp_path, depth, expected):
    fit = _fit_json(tmp_path)
    text = "(" * depth + "pull_mm_s" + ")" * depth + " <= 5"
    _check(tmp_path, _optimise(fit, "--constraint", text), expected)


# ---------------------------------------------------------------- design

def test_design_with_an_invalid_fractional_factorial_generator_is_one_line(tmp_path):
    _check(tmp_path, ["design", "--type", "fractional-factorial", "--factor", "a:0:1", "--factor", "b:0:1",
                      "--factor", "c:0:1", "--generator", "a b z", "-o", tmp_path / "d.csv"], "--generator 'a b z'")


def test_design_with_a_factor_low_that_is_not_a_number_is_one_line(tmp_path):
    toml = tmp_path / "f.toml"
    toml.write_text('[factors.angle_deg]\nlow = "zero"\nhigh = 90\n')
    _check(tmp_path, ["design", "--type", "full-factorial", "--factors-file", toml, "-o", tmp_path / "d.csv"],
           "factor angle_deg low = 'zero' is not a number")


def test_design_with_100000_levels_is_refused_with_the_limit(tmp_path):
    _check(tmp_path, ["design", "--type", "full-factorial", "--factor", "a:0:1", "--factor", "b:0:1",
                      "--levels", "100000", "-o", tmp_path / "d.csv"],
           "10,000,000,000 runs; at most 100,000 are made")


# ---------------------------------------------------------------- diagnose

def _diagnose(tmp_path, data, *extra):
    return ["diagnose", data, "--factors", FACTORS, "--response", "force_N", "--json", tmp_path / "out" / "d.json",
            *extra]


@pytest.mark.parametrize("values, expected", [(5.0, "no variation (all runs at 5)"),
                                              (0.0, "no variation (all runs at 0)"),
                                              (TABLE6["force_N"] * 1e299, "too large to square")],
                         ids=["constant", "all zero", "near 1e300"])
def test_diagnose_of_a_response_without_variation_or_too_large_is_bad_input(tmp_path, values, expected):
    data = _table(tmp_path, force_N=values)
    _check(tmp_path, _diagnose(tmp_path, data), expected)


def test_diagnose_with_more_folds_than_runs_is_refused(tmp_path):
    data = _table(tmp_path)
    _check(tmp_path, _diagnose(tmp_path, data, "--cv-folds", "1000"), "--cv-folds 1000 is more than the 36 runs")


def test_diagnose_of_a_file_with_a_repeated_column_name_is_refused(tmp_path):
    data = tmp_path / "rep.csv"
    data.write_text(_table(tmp_path, "x.csv").read_text().replace("time_s", "force_N", 1))
    _check(tmp_path, _diagnose(tmp_path, data), "repeats the column name 'force_N'")


# ---------------------------------------------------------------- report, validate, run

def test_report_study_that_is_a_file_says_so(tmp_path):
    study = tmp_path / "study.txt"
    study.write_text("x")
    _check(tmp_path, ["report", "--study", study, "-o", tmp_path / "r.html"], "is a file; give the study folder")


def test_validate_runs_with_only_a_header_is_refused(tmp_path):
    runs = tmp_path / "runs.csv"
    runs.write_text("angle_deg,pull_mm_s,twist_rad_s,force_N,time_s,status\n")
    _check(tmp_path, ["validate", "--runs", runs, "-o", tmp_path / "out" / "v.json"], "has a header but no rows")


def test_validate_runs_with_a_repeated_column_name_is_refused(tmp_path):
    runs = tmp_path / "runs.csv"
    runs.write_text("angle_deg,pull_mm_s,twist_rad_s,force_N,force_N,time_s\n0,10,0,25,25,0.5\n")
    _check(tmp_path, ["validate", "--runs", runs, "-o", tmp_path / "v.json"], "repeats the column name 'force_N'")


def test_run_of_a_design_with_a_repeated_column_name_is_refused(tmp_path):
    design = write_design(tmp_path / "d.csv", [(1, 60, 5, 0, 1)], header="run,angle_deg,pull_mm_s,twist_rad_s,run\n")
    _check(tmp_path, ["run", design, "-o", tmp_path / "r.csv", "--solver", FAKE], "repeats the column name 'run'")


def test_report_lists_a_deeply_nested_piece_as_unreadable_instead_of_crashing(tmp_path):
    (tmp_path / "reports").mkdir()
    (tmp_path / "reports" / "fit.json").write_text("[" * 200_000 + "]" * 200_000)
    res = run_main(["report", "--study", tmp_path, "--no-figures", "--json", tmp_path / "summary.json"])
    assert res.code == 0 and res.exception is None, res.err
    missing = {m["piece"]: m["reason"] for m in json.loads((tmp_path / "summary.json").read_text())["missing"]}
    assert "nests 200000 levels deep" in missing["fit"]


# ---------------------------------------------------------------- found by the fuzz harness (tests/test_fuzz_cli.py)

def _csv(tmp_path, text):
    path = tmp_path / "data.csv"
    path.write_text(text)
    return path


@pytest.mark.parametrize("text, field", [("a,b,y\n0,0,1\n1,0,-1\n0,1,2\n1,1,-2\n0.5,0.5,0\n", "cv_percent"),
                                         ("a,b,y\n0,0,0\n0,0,0\n0,0,0\n0,1,0\n1,0,1\n", None)],
                         ids=["zero mean", "exact fit"])
def test_fit_statistics_that_are_undefined_are_null_not_a_crash(tmp_path, text, field):
    out = tmp_path / "fit.json"
    res = run_main(["fit", _csv(tmp_path, text), "--factors", "a,b", "--response", "y", "--model", "linear",
                    "--json", out])
    assert res.code == 0 and res.exception is None and not res.warnings, (res.err, res.warnings)
    fit = json.loads(out.read_text())["responses"]["y"]["fit"]
    assert field is None or fit[field] is None


def test_fit_of_a_response_spanning_hundreds_of_decades_skips_box_cox(tmp_path):
    out = tmp_path / "fit.json"
    res = run_main(["fit", _csv(tmp_path, "a,b,y\n0,0,1\n0,0,3.624e-262\n0,1,1\n1,0,1\n"), "--factors", "a,b",
                    "--response", "y", "--model", "linear", "--json", out, "-q"])
    assert res.code == 0 and res.exception is None and not res.warnings, res.err
    assert "not applicable" in json.loads(out.read_text())["responses"]["y"]["box_cox"]["recommendation"]


def test_a_param_of_1e999_is_one_line(tmp_path):
    design = write_design(tmp_path / "d.csv", [(1, 60, 5, 0)])
    _check(tmp_path, ["run", design, "-o", tmp_path / "r.csv", "--solver", FAKE, "--param", "stiffness_N_mm=1e999"],
           "'1e999' is not a finite number")


def test_a_goal_range_too_narrow_for_floating_point_is_one_line(tmp_path):
    fit = _fit_json(tmp_path)
    _check(tmp_path, ["optimise", fit, "--goal", "force_N=min:0:2.23e-309", "--no-plot"], "too narrow")


def test_a_negative_design_seed_is_one_line(tmp_path):
    _check(tmp_path, ["design", "--type", "full-factorial", "--factor", "a:0:1", "--seed", "-1", "-o",
                      tmp_path / "d.csv"], "--seed -1 must be a whole number >= 0")


def test_diagnose_of_a_design_that_aliases_the_base_model_is_one_line(tmp_path):
    data = _csv(tmp_path, "a,b,y\n" + "".join(f"{v},{v},{v * v + (v % 3)}\n" for v in range(12)))
    _check(tmp_path, ["diagnose", data, "--factors", "a,b", "--response", "y", "--base", "linear"], "aliased")


def test_a_fit_json_whose_covariance_has_a_negative_variance_is_refused(tmp_path):
    fit = _fit_json(tmp_path)
    data = json.loads(fit.read_text())
    data["responses"]["force_N"]["model"]["cov_coded"][1][1] = -1.0
    fit.write_text(json.dumps(data))
    _check(tmp_path, _optimise(fit), "cov_coded[1][1] = -1 is a negative variance")


def test_an_error_quoting_a_carriage_return_from_a_file_stays_one_line(tmp_path):
    fit = _fit_json(tmp_path)
    data = json.loads(fit.read_text())
    data["responses"]["\r\nforce"] = None
    fit.write_text(json.dumps(data))
    line = _check(tmp_path, _optimise(fit), "responses.\\r\\nforce must be an object, not null")
    assert "\r" not in line


def test_a_bound_too_narrow_to_resolve_in_coded_units_is_one_line(tmp_path):
    fit = _fit_json(tmp_path)
    _check(tmp_path, _optimise(fit, "--bound", "angle_deg=0:2.22e-16"), "narrower than 1e-09 of the fitted range")


def test_diagnose_with_training_folds_too_small_for_the_base_model_is_one_line(tmp_path):
    data = _csv(tmp_path, "a,b,y\n0,0,0\n0,0,0\n0,0,0\n1,0,0\n0,1,0\n1,1,1\n")
    _check(tmp_path, ["diagnose", data, "--factors", "a,b", "--response", "y", "--base", "linear", "--cv-folds", "2"],
           "a training fold keeps 3 of the 6 runs; testing a candidate needs 6")


def test_diagnose_with_a_candidate_column_too_large_to_square_is_one_line(tmp_path):
    rows = "".join(f"{i % 3},{i // 3 % 3},{i * 0.7 + (i % 2)},{1e299 if i == 5 else 0}\n" for i in range(12))
    data = _csv(tmp_path, "a,b,y,z\n" + rows)
    _check(tmp_path, ["diagnose", data, "--factors", "a,b", "--response", "y", "--base", "linear", "--cv-folds", "4"],
           "column 'z' reaches 1e+299, too large to square")


# ---------------------------------------------------------------- audit s12

def test_augment_of_a_folder_or_a_too_deep_json_is_one_line(tmp_path):
    _check(tmp_path, ["augment", tmp_path, "--runs", "2", "-o", tmp_path / "x.csv"], "is a folder, not a file")
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000)
    _check(tmp_path, ["augment", deep, "--runs", "2", "-o", tmp_path / "x.csv"], "nests 100000 levels deep")


@pytest.mark.parametrize("command", ["optimise", "diagnose", "augment"])
def test_a_negative_seed_is_one_line(tmp_path, command):
    if command == "optimise":
        argv = _optimise(_fit_json(tmp_path), "--seed", "-1")
    elif command == "diagnose":
        argv = ["diagnose", _table(tmp_path), "--factors", FACTORS, "--response", "force_N", "--seed", "-1"]
    else:
        argv = ["augment", tmp_path / "diag.json", "--runs", "2", "-o", tmp_path / "x.csv", "--seed", "-1"]
    _check(tmp_path, argv, "--seed must not be negative, got -1" if command != "optimise"
           else "--seed must be a whole number from 0 to 4294967295, got -1")


def test_an_optimise_seed_beyond_32_bits_is_one_line(tmp_path):
    _check(tmp_path, _optimise(_fit_json(tmp_path), "--seed", str(2**64)), "from 0 to 4294967295")


@pytest.mark.parametrize("levels, expected", [("0", "--candidate-levels must be at least 2"),
                                              ("100000", "would give 10,000,000,000 candidate points; at most 100,000")])
def test_optimal_design_candidate_levels_zero_or_huge_are_one_line(tmp_path, levels, expected):
    _check(tmp_path, ["design", "--type", "optimal", "--factor", "a:0:1", "--factor", "b:0:1", "--runs", "6",
                      "--model", "quadratic", "--candidate-levels", levels, "-o", tmp_path / "d.csv"], expected)


@pytest.mark.parametrize("option, value, expected", [("--runs", "1001", "--runs 1001 is more than 1,000"),
                                                     ("--starts", "100000000", "--starts 100000000 is more than 1,000")])
def test_an_optimal_design_of_unbounded_runs_or_starts_is_one_line(tmp_path, option, value, expected):
    argv = {"--runs": "6", "--starts": "10", option: value}
    _check(tmp_path, ["design", "--type", "optimal", "--factor", "a:0:1", "--factor", "b:0:1", "--model", "quadratic",
                      "--runs", argv["--runs"], "--starts", argv["--starts"], "-o", tmp_path / "d.csv"], expected)


@pytest.mark.parametrize("extra, expected", [
    (["--step-size", "1e308"], "reach a coded distance of inf; at most 1e+06"),
    (["--step-size", "inf"], "reach a coded distance of inf"),
    (["--steps", "100000000"], "--steps 100000000 is more than 1,000")])
def test_a_path_of_steepest_ascent_too_far_or_too_long_is_one_line(tmp_path, extra, expected):
    # --step-size 1e308 printed numpy overflow warnings and wrote null points with exit 0; 1e8 steps never ended
    _check(tmp_path, ["fit", _table(tmp_path), "--factors", FACTORS, "--response", "force_N", "-q", "--path",
                      "ascent", *extra], expected)


@pytest.mark.parametrize("command", ["fit", "diagnose"])
def test_a_factor_given_two_ranges_is_one_line(tmp_path, command):
    # the later --range used to win silently
    _check(tmp_path, [command, _table(tmp_path), "--factors", FACTORS, "--response", "force_N", "--range",
                      "angle_deg=0:90", "--range", "angle_deg=0:45"], "--range gives angle_deg twice")
