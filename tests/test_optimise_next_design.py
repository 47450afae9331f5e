"""rsm optimise --next-design: the best solutions written as the next design to run, so that the
optimum can be run (on the solver or in the lab) and the fit confirmed there with rsm confirm."""
import csv
import json

import pytest

from rsm.cli import main
from rsm.factors import read_sidecar
from test_optimise_equal import FACTORS, _fit_file

GOALS = ["--goal", "force_N=min", "--goal", "time_s=min"]


def rows(path):
    return list(csv.DictReader(open(path)))


def test_the_next_design_holds_the_best_solutions_in_order(tmp_path):
    fit = _fit_file(tmp_path)
    out = tmp_path / "best.csv"
    assert main(["optimise", str(fit), *GOALS, "--solutions", "5", "--next-design", str(out), "--next-runs", "3",
                 "--json", str(tmp_path / "o.json"), "-q"]) == 0
    solutions = json.loads((tmp_path / "o.json").read_text())["solutions"]
    written = rows(out)
    assert len(written) == min(3, len(solutions)) >= 1
    assert list(written[0]) == ["run"] + [f.name for f in FACTORS]
    for row, sol in zip(written, solutions):
        for f in FACTORS:
            assert float(row[f.name]) == pytest.approx(sol["factors"][f.name], rel=1e-9)
    assert [(f.name, f.low, f.high) for f in read_sidecar(out)] == [(f.name, f.low, f.high) for f in FACTORS]


def test_a_held_factor_is_written_at_its_value(tmp_path):
    fit = _fit_file(tmp_path)
    out = tmp_path / "best.csv"
    assert main(["optimise", str(fit), *GOALS, "--goal", "stalk_length_mm=equal:15", "--next-design", str(out),
                 "-q"]) == 0
    assert [float(r["stalk_length_mm"]) for r in rows(out)] == [15.0]


def test_the_optimum_runs_and_is_confirmed_against_the_fit(tmp_path, capsys):
    fit = _fit_file(tmp_path)
    out = tmp_path / "best.csv"
    assert main(["optimise", str(fit), *GOALS, "--goal", "stalk_length_mm=equal:20", "--next-design", str(out),
                 "-q"]) == 0
    assert "then compare with rsm confirm" in capsys.readouterr().out
    # the fit's factors include stalk_length_mm, a parameter of the solver (not of its test double)
    assert main(["run", str(out), "--input", "twist_rad_s=0", "-o", str(tmp_path / "r.csv"), "--fidelity", "coarse",
                 "--workers", "1", "--store", str(tmp_path / "runs.sqlite")]) == 0
    assert main(["confirm", str(fit), "--data", str(tmp_path / "r.csv"), "--json", str(tmp_path / "c.json")]) == 0
    confirmed = json.loads((tmp_path / "c.json").read_text())["rows"]
    assert {r["response"] for r in confirmed} == {"force_N", "time_s"} and all(r["n"] == 1 for r in confirmed)


@pytest.mark.parametrize("extra, message", [
    (["--next-runs", "2"], "--next-runs says how many solutions --next-design writes; give --next-design CSV"),
    (["--next-design", "NEXT", "--next-runs", "0"], "--next-runs must be at least 1"),
    (["--next-design", "best.txt"], "--next-design best.txt must end in .csv"),
])
def test_a_next_design_asked_wrongly_is_one_line_exit_2(tmp_path, capsys, extra, message):
    fit = _fit_file(tmp_path)
    extra = [str(tmp_path / "n.csv") if e == "NEXT" else e for e in extra]
    capsys.readouterr()
    assert main(["optimise", str(fit), *GOALS, *extra, "-q"]) == 2
    assert capsys.readouterr().err.splitlines() == [f"rsm optimise: error: {message}"]


def test_an_existing_design_is_kept_unless_forced(tmp_path, capsys):
    fit = _fit_file(tmp_path)
    out = tmp_path / "best.csv"
    out.write_text("mine\n")
    capsys.readouterr()
    assert main(["optimise", str(fit), *GOALS, "--next-design", str(out), "-q"]) == 2
    assert out.read_text() == "mine\n"
    assert capsys.readouterr().err.splitlines() == [f"rsm optimise: error: {out} exists; pass --force to replace it"]
    assert main(["optimise", str(fit), *GOALS, "--next-design", str(out), "-q", "--force"]) == 0
    assert len(rows(out)) == 1
