"""The conventions every command shares (rsm/cli/common.py): one meaning of --json PATH with '-' for
stdout, --force, the overwrite guard, provenance, the progress bar only on a terminal, and a closed
stdout that ends a command quietly."""
import io
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import rsm
from doubles.harness import FAKE, env, rsm_argv, write_design
from conftest import ROOT, run_cli
from rsm.cli import _discover, build_parser, main
from rsm.cli.common import CampaignProgress, ProgressBar, check_overwrite, written_by
from rsm.errors import RsmInputError

COMMANDS = [m.NAME for m in _discover()]
TABLE6 = Path(__file__).resolve().parents[1] / "rsm" / "data" / "bao2024" / "bao2024_table6_runs.csv"
FACTORS = "angle_deg,pull_mm_s,twist_rad_s"


def _option(command: str, flag: str):
    parser = build_parser()
    sub = next(a for a in parser._actions if hasattr(a, "choices") and isinstance(a.choices, dict))
    return next((a for a in sub.choices[command]._actions if flag in a.option_strings), None)


@pytest.mark.parametrize("command", COMMANDS)
def test_a_malformed_command_line_is_told_with_the_commands_own_usage(command, capsys):
    with pytest.raises(SystemExit) as stop:
        main([command, "--no-such-option", "1"])
    err = capsys.readouterr().err
    assert stop.value.code == 2
    assert err.startswith(f"usage: rsm {command} ") and f"\nrsm {command}: error: " in err


def test_an_unknown_option_is_named_by_the_command_it_was_given_to(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["solve", "--angle-deg", "0", "--pull-mm-s", "5", "--twist-rad-s", "0", "--bogus", "1"])
    err = capsys.readouterr().err
    assert stop.value.code == 2
    assert err.startswith("usage: rsm solve ")
    assert err.rstrip().endswith("rsm solve: error: unrecognized arguments: --bogus 1")


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_takes_json_path_with_dash_for_stdout_and_force(command):
    option = _option(command, "--json")
    assert option is not None and option.nargs is None and option.metavar == "PATH"   # a value, always
    assert "'-' for stdout" in option.help
    assert _option(command, "--force") is not None


def _stdout_json(argv, capsys) -> dict:
    assert main([str(a) for a in argv]) == 0
    out = capsys.readouterr().out
    return json.loads(out)   # nothing but the JSON on stdout


def test_json_dash_puts_only_the_json_on_stdout_for_design_fit_run_and_solve(tmp_path, capsys):
    doc = _stdout_json(["design", "--preset", "bao2024", "-o", tmp_path / "d.csv", "--json", "-"], capsys)
    assert doc["runs"] == 36 and doc["command"][:2] == ["rsm", "design"] and "rsm_version" in doc
    doc = _stdout_json(["fit", TABLE6, "--factors", FACTORS, "--response", "force_N", "--json", "-"], capsys)
    assert doc["command"][:2] == ["rsm", "fit"] and "force_N" in doc["responses"]
    design = write_design(tmp_path / "r.csv", [(1, 0, 10, 0), (2, 45, 5, 1.57)])
    doc = _stdout_json(["run", design, "-o", tmp_path / "out.csv", "--solver", FAKE, "--workers", "1",
                        "--json", "-"], capsys)
    assert doc["solved"] == 2 and doc["command"][:2] == ["rsm", "run"]
    doc = _stdout_json(["solve", "--angle-deg", "0", "--pull-mm-s", "0", "--twist-rad-s", "0", "--json", "-"], capsys)
    assert doc["status"] == "no_load" and doc["command"][:2] == ["rsm", "solve"]


def test_a_json_file_that_another_program_wrote_needs_force_and_an_earlier_one_is_replaced(tmp_path, capsys):
    out = tmp_path / "fit.json"
    out.write_text('{"mine": true}\n')
    argv = ["fit", str(TABLE6), "--factors", FACTORS, "--response", "force_N", "-q", "--json", str(out)]
    assert main(argv) == 2
    assert "pass --force" in capsys.readouterr().err and out.read_text() == '{"mine": true}\n'
    assert main(argv + ["--force"]) == 0 and written_by(out, "fit")
    assert main(argv) == 0   # an earlier rsm fit output: a rerun replaces it without asking
    assert not written_by(out, "diagnose")   # but it is not diagnose's, which would refuse it


def test_the_overwrite_guard_says_what_the_file_is_not_in_one_line(tmp_path):
    path = tmp_path / "x.csv"
    path.write_text("a\n")
    with pytest.raises(RsmInputError, match=r"x.csv exists and is not an rsm run result; pass --force to replace it"):
        check_overwrite(path, False, lambda p: False, "an rsm run result")
    assert check_overwrite(path, True) == path and check_overwrite(path, False, lambda p: True) == path
    assert path.read_text() == "a\n"


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_the_campaign_bar_counts_done_failed_and_reused_over_every_campaign(monkeypatch):
    stream = _Terminal()
    monkeypatch.setattr(sys, "stderr", stream)
    with CampaignProgress("rsm run") as progress:
        progress.start(total=4, reused=1)
        progress.finish("ok")
        progress.finish("timeout")
        progress.close()                       # the end of one campaign: the bar goes on
        progress.start(total=2, reused=0)
        progress.finish("ok")
    text = stream.getvalue()
    assert "4/6" in text and "done=2" in text and "failed=1" in text and "reused=1" in text


def test_no_bar_when_stderr_is_not_a_terminal(monkeypatch):
    stream = io.StringIO()
    monkeypatch.setattr(sys, "stderr", stream)
    with ProgressBar("x", "run", 3) as bar:
        bar.update(3)
    assert bar.bar is None and stream.getvalue() == ""


def _into_a_closed_pipe(*argv):
    read, write = os.pipe()
    os.close(read)   # the reader went away before the command wrote anything, as `| head` does
    try:
        return subprocess.run(rsm_argv(*argv), stdout=write, stderr=subprocess.PIPE, text=True, env=env(), timeout=300)
    finally:
        os.close(write)


def test_a_closed_stdout_ends_diagnose_quietly_with_the_sigpipe_status(tmp_path):
    report = tmp_path / "d.json"
    res = _into_a_closed_pipe("diagnose", TABLE6, "--factors", FACTORS, "--response", "force_N",
                              "--cv-repeats", "1", "--json", report)
    assert res.stderr == "" and res.returncode == 128 + 13
    assert written_by(report, "diagnose")   # what was asked for was written before stdout failed


def test_a_closed_stdout_ends_json_to_stdout_quietly(tmp_path):
    res = _into_a_closed_pipe("design", "--preset", "bao2024", "-o", tmp_path / "d.csv", "--json", "-")
    assert res.stderr == "" and res.returncode == 141


def test_a_fit_written_by_a_newer_rsm_is_read_with_one_warning_line(tmp_path, capsys):
    fit = tmp_path / "fit.json"
    assert main(["fit", str(TABLE6), "--factors", FACTORS, "--response", "force_N", "--json", str(fit), "-q"]) == 0
    doc = json.loads(fit.read_text())
    doc["rsm_version"] = "99.0.0"
    fit.write_text(json.dumps(doc))
    capsys.readouterr()
    assert main(["optimise", str(fit), "--goal", "force_N=min:5:15", "-q"]) == 0
    warnings = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert warnings == [f"rsm optimise: warning: {fit} was written by rsm 99.0.0, newer than this rsm "
                        f"{rsm.__version__}; it is read as this version understands it"]


@pytest.mark.parametrize("version", ["0.1.0", "0.0.9", "0.1.0.dev3", None, 7])
def test_no_warning_for_a_file_of_this_or_an_older_rsm_or_an_unreadable_version(version, capsys):
    from rsm.cli.common import warn_if_newer

    warn_if_newer({"rsm_version": version}, "f.json", "optimise")
    assert capsys.readouterr().err == ""


def test_a_broken_extension_module_is_one_line_naming_its_file_and_exit_2_not_a_silent_skip(tmp_path):
    """A command file without run(args) used to be skipped: the command was simply missing from rsm."""
    folder = tmp_path / "more_commands"
    folder.mkdir()
    (folder / "half_done.py").write_text('NAME = "half-done"\nHELP = "a command without run"\n\n\n'
                                         'def add_arguments(p):\n    pass\n')
    code = ("import sys, rsm.cli.commands as c; c.__path__.append(sys.argv[1]); "
            "from rsm.cli import main; sys.exit(main(['fit', '--help']))")
    res = subprocess.run([sys.executable, "-c", code, str(folder)], capture_output=True, text=True,
                         cwd=Path(rsm.__file__).parents[1])
    assert res.returncode == 2, res.stdout
    assert res.stderr.splitlines() == [f"rsm: error: command {folder / 'half_done.py'} defines no run(args) -> int"]


def test_python_dash_m_rsm_is_the_rsm_command_line(tmp_path):
    done = subprocess.run([sys.executable, "-m", "rsm", "design", "--help"], capture_output=True, text=True,
                          env=env(), cwd=tmp_path, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("usage: rsm design")
    bad = subprocess.run([sys.executable, "-m", "rsm", "fit", str(tmp_path / "none.csv"), "--factors", "a",
                          "--response", "y"], capture_output=True, text=True, env=env(), cwd=tmp_path, timeout=120)
    assert bad.returncode == 2 and bad.stderr.startswith("rsm fit: error:") and len(bad.stderr.splitlines()) == 1


def test_a_subprocess_of_the_tests_imports_this_checkouts_rsm_and_solver_from_any_folder(tmp_path):
    """A worktree sharing another checkout's venv: the editable install points at that checkout, so a
    subprocess started from another folder (or through the venv's rsm script) would test its code."""
    probe = "import rsm, solver; print(rsm.__file__); print(solver.__file__)"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env(), cwd=tmp_path,
                          check=True, timeout=120)
    assert done.stdout.split() == [str(ROOT / "rsm" / "__init__.py"), str(ROOT / "solver" / "__init__.py")]
    assert env()["PYTHONPATH"].split(os.pathsep)[0] == str(ROOT)
    assert run_cli("design", "--help", cwd=tmp_path).stdout.startswith("usage: rsm design")
