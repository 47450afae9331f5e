"""scripts/posture_design.py: named postures from optimisation JSON files and fixed points become a
design CSV that `rsm run` reads; bad input is one line and exit status 2."""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from rsm.runs.design import read_design

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "posture_design.py"
spec = importlib.util.spec_from_file_location("posture_design", SCRIPT)
posture_design = importlib.util.module_from_spec(spec)
spec.loader.exec_module(posture_design)


def _optimum(path: Path, angle=61.25, pull=2.5, twist=1.125) -> Path:
    path.write_text(json.dumps({"solutions": [
        {"factors": {"angle_deg": angle, "pull_mm_s": pull, "twist_rad_s": twist}},
        {"factors": {"angle_deg": 10.0, "pull_mm_s": 10.0, "twist_rad_s": 0.0}}]}))
    return path


def test_the_best_solution_and_the_fixed_points_become_named_design_rows(tmp_path):
    out = tmp_path / "designs" / "postures.csv"
    code = posture_design.main(["-o", str(out), "--optimum", f"best={_optimum(tmp_path / 'opt.json')}",
                                "--point", "table10=58.402,3,2.115"])
    assert code == 0
    design = read_design(out)
    assert [c[0] for c in design.cells] == ["best", "table10"]
    assert design.inputs[0] == {"angle_deg": 61.25, "pull_mm_s": 2.5, "twist_rad_s": 1.125}
    assert design.inputs[1] == {"angle_deg": 58.402, "pull_mm_s": 3.0, "twist_rad_s": 2.115}


def test_an_optimum_is_written_to_a_thousandth_so_its_round_off_does_not_move_the_posture(tmp_path):
    # the demo's retention optimum on two CPUs: 58.7218466 and 58.7218464 degrees (numpy's SIMD tanh)
    rows = []
    for i, angle in enumerate((58.7218466, 58.7218464)):
        out = tmp_path / f"p{i}.csv"
        assert posture_design.main(["-o", str(out), "--optimum",
                                    f"best={_optimum(tmp_path / f'o{i}.json', angle, 9.9999996, 1.4409189)}"]) == 0
        rows.append(out.read_text())
    assert rows[0] == rows[1] == "run,angle_deg,pull_mm_s,twist_rad_s\nbest,58.722,10.0,1.441\n"


@pytest.mark.parametrize("args, message", [
    (["--point", "a=1,2"], "three numbers"),
    (["--point", "bad name=1,2,3"], "NAME=VALUE"),
    (["--point", "a=1,2,3", "--point", "a=4,5,6"], "given twice"),
    (["--optimum", "a=missing.json"], "cannot read optimisation"),
    ([], "at least one"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, args, message):
    assert posture_design.main(["-o", str(tmp_path / "x.csv"), *args]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not (tmp_path / "x.csv").exists()


def test_an_optimisation_without_a_solution_is_refused(tmp_path, capsys):
    empty = tmp_path / "empty.json"
    empty.write_text(json.dumps({"solutions": []}))
    assert posture_design.main(["-o", str(tmp_path / "x.csv"), "--optimum", f"a={empty}"]) == 2
    assert "has no solution" in capsys.readouterr().err
