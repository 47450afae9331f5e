"""rsm run end to end with the test double: outputs, reuse, summary JSON, and bad input."""
import json
import sqlite3

import pytest

from doubles.harness import FAKE, read_json, store_rows, write_design
from rsm.cli import main
from rsm.factors import Factor, read_sidecar, write_sidecar

ROWS = [(1, 0, 10, 0), (2, 45, 5, 1.57), (3, 90, 0, 3.14), (4, 30, 2.5, 0.5)]


@pytest.fixture
def design(tmp_path):
    path = write_design(tmp_path / "design.csv", ROWS)
    write_sidecar(path, [Factor("angle_deg", 0, 90), Factor("pull_mm_s", 0, 10), Factor("twist_rad_s", 0, 3.14)])
    return path


def rsm_run(design, out, *extra, log_dir=None, workers=1):
    args = ["run", str(design), "-o", str(out), "--solver", FAKE, "--workers", str(workers), *map(str, extra)]
    if log_dir is not None:
        args += ["--param", f"log_dir={log_dir}"]
    return main(args)


def solver_calls(log_dir):
    return sum(len(p.read_text().splitlines()) for p in log_dir.glob("solve-*.log"))


def test_output_has_design_columns_then_responses_status_reason_key_and_outcome_in_design_order(design, tmp_path):
    out = tmp_path / "results" / "r.csv"
    assert rsm_run(design, out) == 0
    lines = out.read_text().splitlines()
    assert lines[0] == "run,angle_deg,pull_mm_s,twist_rad_s,force_N,time_s,status,reason,run_key,outcome"
    assert [line.split(",")[:4] for line in lines[1:]] == [[str(v) for v in r] for r in ROWS]
    keys = {r["run_key"]: r for r in store_rows(tmp_path / "results" / "runs.sqlite")}
    for line in lines[1:]:
        cells = line.split(",")
        assert cells[6] == "ok" and cells[9] == "detached" and float(cells[4]) == keys[cells[8]]["force_N"]
        assert float(cells[5]) == keys[cells[8]]["time_s"]


def test_the_design_sidecar_is_copied_beside_the_output(design, tmp_path):
    out = tmp_path / "r.csv"
    rsm_run(design, out)
    assert read_sidecar(out) == read_sidecar(design)


def test_json_summary_has_counts_paths_wall_time_and_provenance(design, tmp_path):
    out, js = tmp_path / "r.csv", tmp_path / "reports" / "run.json"
    assert rsm_run(design, out, "--json", js) == 0
    summary = read_json(js)
    assert (summary["solved"], summary["reused"], summary["failed"]) == (4, 0, 0)
    assert summary["command"][:2] == ["rsm", "run"] and summary["rsm_version"]
    assert str(out) in summary["paths_written"] and str(js) in summary["paths_written"]
    assert str(tmp_path / "runs.sqlite") in summary["paths_written"]
    assert summary["wall_s"] > 0 and summary["statuses"] == {"ok": 4}


def test_a_rerun_reuses_every_run_and_writes_the_same_output(design, tmp_path):
    out, log = tmp_path / "r.csv", tmp_path / "log"
    log.mkdir()
    rsm_run(design, out, log_dir=log)
    first = out.read_text()
    assert rsm_run(design, out, "--json", tmp_path / "s.json", log_dir=log) == 0
    summary = read_json(tmp_path / "s.json")
    assert (summary["solved"], summary["reused"]) == (0, 4)
    assert out.read_text() == first
    assert solver_calls(log) == 4


def test_a_changed_parameter_is_a_new_run(design, tmp_path):
    out = tmp_path / "r.csv"
    rsm_run(design, out)
    assert rsm_run(design, out, "--param", "viscosity_s=0.002", "--json", tmp_path / "s.json") == 0
    assert read_json(tmp_path / "s.json")["solved"] == 4
    assert len(store_rows(tmp_path / "runs.sqlite")) == 8


def test_identical_design_rows_share_one_solve(tmp_path):
    design = write_design(tmp_path / "d.csv", [(1, 45, 5, 1.57), (2, 45.0, 5.0, 1.57)])
    out, log = tmp_path / "r.csv", tmp_path / "log"
    log.mkdir()
    assert rsm_run(design, out, log_dir=log) == 0
    rows = out.read_text().splitlines()[1:]
    assert rows[0].split(",")[4:] == rows[1].split(",")[4:]
    assert solver_calls(log) == 1


def test_workers_solve_with_one_blas_and_openmp_thread(design, tmp_path):
    rsm_run(design, tmp_path / "r.csv", workers=2)
    infos = [json.loads(r["info_json"]) for r in store_rows(tmp_path / "runs.sqlite")]
    assert {(i["omp_threads"], i["openblas_threads"]) for i in infos} == {("1", "1")}


def test_no_separation_and_no_load_have_empty_responses_and_exit_zero(tmp_path):
    design = write_design(tmp_path / "d.csv", [(1, 45, 5, 1.57), (2, 60, 5, 1.57), (3, 30, 0, 0)])
    out = tmp_path / "r.csv"
    assert rsm_run(design, out, "--param", "no_sep_at_angle_deg=60") == 0
    rows = [line.split(",") for line in out.read_text().splitlines()[1:]]
    assert [r[6] for r in rows] == ["ok", "no_separation", "no_load"]
    assert rows[1][4:6] == ["", ""] and rows[2][4:6] == ["", ""]
    assert "did not separate" in rows[1][7]
    assert [r[9] for r in rows] == ["detached", "no_separation", ""]


def test_a_history_is_kept_for_each_solved_run(design, tmp_path):
    from rsm.runs.store import RunStore
    rsm_run(design, tmp_path / "r.csv")
    store = RunStore(tmp_path / "runs.sqlite")
    for row in store.all_runs():
        hist = store.history(row["run_key"])
        assert len(hist["t_s"]) == len(hist["force_history_N"]) > 10
        assert max(hist["force_history_N"]) == row["force_N"]


def test_an_existing_file_that_is_not_a_run_result_is_not_overwritten(design, tmp_path, capsys):
    out = tmp_path / "precious.csv"
    out.write_text("a,b\n1,2\n")
    assert rsm_run(design, out) == 2
    assert "--force" in capsys.readouterr().err
    assert out.read_text() == "a,b\n1,2\n"
    assert rsm_run(design, out, "--force") == 0


# ---------------------------------------------------------------- bad input: one line, exit 2, no run

def _bad(tmp_path, rows=None, header=None, extra=(), out=None):
    kwargs = {} if header is None else {"header": header}
    design = write_design(tmp_path / "d.csv", ROWS if rows is None else rows, **kwargs)
    return design, (out or tmp_path / "out" / "r.csv"), list(extra)


BAD = {
    "unknown column": dict(header="run,angle_deg,pull_mm_s,twist_rad_s,speed\n", rows=[(1, 0, 10, 0, 3)]),
    "missing input column": dict(header="run,angle_deg,pull_mm_s\n", rows=[(1, 0, 10)]),
    "angle above 180": dict(rows=[(1, 0, 10, 0), (2, 200, 5, 1)]),
    "negative pull speed": dict(rows=[(1, 0, -10, 0)]),
    "negative twist speed": dict(rows=[(1, 0, 10, -1)]),
    "not a number": dict(rows=[(1, "abc", 10, 0)]),
    "empty cell": dict(rows=[(1, "", 10, 0)]),
    "empty design": dict(rows=[]),
    "param without value": dict(extra=["--param", "viscosity_s"]),
    "unknown param": dict(extra=["--param", "no_such_thing=1"]),
    "param not a number": dict(extra=["--param", "viscosity_s=fast"]),
    "bad solver spec": dict(extra=["--solver", "os.system('x')"]),
    "missing solver module": dict(extra=["--solver", "no_such_module:simulate"]),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_one_line_exit_2_before_any_run(case, tmp_path, capsys):
    design, out, extra = _bad(tmp_path, **BAD[case])
    args = ["run", str(design), "-o", str(out), "--workers", "1", *extra]
    if "--solver" not in extra:
        args += ["--solver", FAKE]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("rsm run: error: ") and "\n" not in err and "Traceback" not in err
    assert not out.exists() and not (out.parent / "runs.sqlite").exists()


def test_missing_design_file_is_one_line_error(tmp_path, capsys):
    assert main(["run", str(tmp_path / "nope.csv"), "-o", str(tmp_path / "r.csv"), "--solver", FAKE]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_unwritable_output_path_is_one_line_error_before_any_run(design, tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["run", str(design), "-o", str(blocker / "r.csv"), "--solver", FAKE]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("rsm run: error: cannot") and "\n" not in err


def test_output_that_is_a_folder_is_refused(design, tmp_path, capsys):
    (tmp_path / "dir.csv").mkdir()
    assert main(["run", str(design), "-o", str(tmp_path / "dir.csv"), "--solver", FAKE]) == 2
    assert "folder" in capsys.readouterr().err


def test_json_dash_prints_the_summary_on_stdout(design, tmp_path, capsys):
    assert rsm_run(design, tmp_path / "r.csv", "--json", "-") == 0
    assert json.loads(capsys.readouterr().out)["solved"] == 4


def test_store_is_valid_sqlite_after_a_campaign(design, tmp_path):
    rsm_run(design, tmp_path / "r.csv", workers=2)
    db = sqlite3.connect(tmp_path / "runs.sqlite")
    assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    assert db.execute("SELECT count(*) FROM claims").fetchone()[0] == 0



def test_no_progress_bar_when_stderr_is_not_a_terminal(design, tmp_path):
    from doubles.harness import run_rsm

    proc = run_rsm("run", design, "-o", tmp_path / "r.csv", "--solver", FAKE, "--workers", "1")
    assert proc.returncode == 0, proc.stderr
    assert "run/s" not in proc.stderr and "%|" not in proc.stderr
    assert proc.stdout.startswith("rsm run: 4 runs: 4 solved and 0 failed now, 0 reused from the store")


def test_a_solver_source_edit_changes_its_version_and_so_the_run_keys(tmp_path, monkeypatch):
    from rsm.runs.solvers import solver_version

    pkg = tmp_path / "edited_solver"
    pkg.mkdir()
    (pkg / "__init__.py").write_text('SOLVER_VERSION = "1.0"\n')
    (pkg / "physics.py").write_text("K = 1.0\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    before = solver_version("edited_solver:simulate")
    (pkg / "physics.py").write_text("K = 2.0\n")
    after = solver_version("edited_solver:simulate")
    assert before.startswith("1.0+src.") and after.startswith("1.0+src.") and before != after


def test_param_values_take_the_type_of_the_default(tmp_path):
    from rsm.runs.solvers import build_params, resolve_solver

    ref = resolve_solver(FAKE)
    overrides, params = build_params(ref, ["viscosity_s=2", "flaky_dir=123"])
    assert overrides == {"viscosity_s": 2.0, "flaky_dir": "123"}
    assert isinstance(params["viscosity_s"], float) and params["flaky_dir"] == "123"
    assert build_params(ref, ["viscosity_s=2.0"])[1] == build_params(ref, ["viscosity_s=2"])[1]


def test_a_param_given_twice_is_refused(design, tmp_path, capsys):
    assert rsm_run(design, tmp_path / "r.csv", "--param", "sleep_s=0", "--param", "sleep_s=1") == 2
    assert "given twice" in capsys.readouterr().err


def test_a_design_saved_with_a_byte_order_mark_is_read(tmp_path):
    design = tmp_path / "d.csv"
    design.write_text("\ufeffrun,angle_deg,pull_mm_s,twist_rad_s\n1,45,5,1.57\n", encoding="utf-8")
    assert rsm_run(design, tmp_path / "r.csv") == 0
    assert (tmp_path / "r.csv").read_text().startswith("run,angle_deg,")


# ---------------------------------------------------------------- another solver's names

OTHER = "doubles.other_solver:solve"


def test_another_solver_runs_end_to_end_with_its_own_input_and_output_names(tmp_path):
    from doubles.other_solver import ReactorParams, yield_pct

    design = tmp_path / "reactor.csv"
    rows = [(1, 60, 150), (2, 80, 200), (3, 100, 0), (4, 95, 260)]
    design.write_text("run,temperature_C,pressure_kPa\n" + "".join(f"{r},{t},{p}\n" for r, t, p in rows))
    out = tmp_path / "r.csv"
    args = ["run", str(design), "-o", str(out), "--solver", OTHER, "--workers", "1", "--json", str(tmp_path / "s.json")]
    assert main(args) == 0
    lines = [line.split(",") for line in out.read_text().splitlines()]
    assert lines[0] == ["run", "temperature_C", "pressure_kPa", "yield_pct", "status", "reason", "run_key", "outcome"]
    for (run, t, p), cells in zip(rows, lines[1:]):
        assert cells[:3] == [str(run), str(t), str(p)]
        if p == 0:
            assert cells[3:6] == ["", "no_load", "no pressure: no reaction"]
        else:
            assert cells[4] == "ok" and float(cells[3]) == yield_pct(t, p, ReactorParams())
    assert read_json(tmp_path / "s.json")["solved"] == 4
    assert main(args) == 0 and read_json(tmp_path / "s.json")["reused"] == 4   # the store keeps its runs too


def test_another_solvers_parameters_are_its_own(tmp_path):
    from doubles.other_solver import ReactorParams, yield_pct

    design = tmp_path / "reactor.csv"
    design.write_text("temperature_C,pressure_kPa\n70,180\n")
    out = tmp_path / "r.csv"
    assert main(["run", str(design), "-o", str(out), "--solver", OTHER, "--workers", "1",
                 "--param", "best_temperature_C=70"]) == 0
    assert float(out.read_text().splitlines()[1].split(",")[2]) == yield_pct(70, 180, ReactorParams(70.0))


def test_a_design_with_this_projects_columns_is_refused_for_another_solver(tmp_path, capsys):
    design = write_design(tmp_path / "d.csv", ROWS)
    assert main(["run", str(design), "-o", str(tmp_path / "r.csv"), "--solver", OTHER, "--workers", "1"]) == 2
    assert "column 'angle_deg' is not a solver input or a solver parameter (expected temperature_C, pressure_kPa" in capsys.readouterr().err


def test_a_solver_that_declares_no_names_is_refused_in_one_line(tmp_path, monkeypatch, capsys):
    pkg = tmp_path / "nameless_solver"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("SOLVER_VERSION = '1'\ndef simulate(x, p, fidelity='default'):\n    pass\n"
                                     "def load_params(o=None):\n    return {}\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    design = write_design(tmp_path / "d.csv", ROWS)
    assert main(["run", str(design), "-o", str(tmp_path / "r.csv"), "--solver", "nameless_solver:simulate"]) == 2
    err = capsys.readouterr().err
    assert "declares INPUT_NAMES and OUTPUT_NAMES" in err and len(err.strip().splitlines()) == 1


def test_the_summary_line_counts_failed_runs_apart_from_the_solved_ones(tmp_path, capsys):
    # "solved 2, failed 2" read as two results; a failed run is attempted now and gives none
    design = tmp_path / "d.csv"
    design.write_text("angle_deg,pull_mm_s,twist_rad_s\n0,5,0\n30,5,0\n60,5,0\n")
    code = main(["run", str(design), "-o", str(tmp_path / "r.csv"), "--store", str(tmp_path / "s.sqlite"),
                 "--solver", FAKE, "--param", "raise_at_angle_deg=30", "--allow-failures", "--retries", "0"])
    assert code == 0
    assert capsys.readouterr().out.startswith("rsm run: 3 runs: 2 solved and 1 failed now, 0 reused from the store")
    code = main(["run", str(design), "-o", str(tmp_path / "r.csv"), "--store", str(tmp_path / "s.sqlite"),
                 "--solver", FAKE, "--param", "raise_at_angle_deg=30", "--allow-failures", "--retries", "0"])
    assert capsys.readouterr().out.startswith("rsm run: 3 runs: 0 solved and 1 failed now, 2 reused from the store")


def test_the_summary_says_when_design_rows_repeat_a_point_and_share_its_result(tmp_path, capsys):
    rows = ROWS + [(5, 45, 5, 1.57), (6, 45, 5, 1.57)]        # a design's repeated centre runs
    path = write_design(tmp_path / "design.csv", rows)
    out = tmp_path / "r.csv"
    assert rsm_run(path, out) == 0
    assert capsys.readouterr().out.startswith(
        "rsm run: 4 runs (6 design rows: 2 repeat another row's point and share its result): 4 solved and 0 failed now")
    lines = out.read_text().splitlines()
    assert len(lines) == 7 and lines[2].split(",")[4:] == lines[5].split(",")[4:] == lines[6].split(",")[4:]
