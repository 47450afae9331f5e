"""rsm optimise --overlay: Design-Expert's overlay plot (graphical optimisation), where every
response goal is met over the two plot factors."""
import json

import pytest

from rsm.cli import main
from rsm.optimise.plot import acceptable_limits
from rsm.optimise.goals import Goal
from test_optimise_equal import _fit_file


def run(tmp_path, *goals):
    out = tmp_path / "o.json"
    assert main(["optimise", str(_fit_file(tmp_path)), *goals, "--overlay", str(tmp_path / "ov.png"),
                 "--no-plot", "-q", "--json", str(out)]) == 0
    return json.loads(out.read_text())


def test_the_overlay_is_drawn_and_its_share_of_goals_met_recorded(tmp_path):
    data = run(tmp_path, "--goal", "force_N=min:6:9", "--goal", "time_s=min:0.9:1.1")
    assert (tmp_path / "ov.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert data["overlay"] == str(tmp_path / "ov.png") and 0 < data["overlay_goals_met_percent"] < 100


def test_limits_no_response_reaches_leave_nothing_or_everything_white(tmp_path):
    everything = run(tmp_path, "--goal", "force_N=min:-1000:1000")
    assert everything["overlay_goals_met_percent"] == 100.0
    nothing = run(tmp_path, "--goal", "force_N=max:1000:2000")
    assert nothing["overlay_goals_met_percent"] == 0.0


def test_each_kind_of_goal_accepts_what_its_desirability_does():
    for kind, want in (("minimize", (None, 5.0)), ("maximize", (1.0, None)), ("target", (1.0, 5.0))):
        goal = Goal("y", kind, 1.0, 5.0, 3.0 if kind == "target" else None)
        assert acceptable_limits(goal) == want


def test_an_overlay_name_not_ending_in_png_is_one_line(tmp_path, capsys):
    fit = _fit_file(tmp_path)
    capsys.readouterr()
    assert main(["optimise", str(fit), "--goal", "force_N=min", "--overlay", str(tmp_path / "ov.jpg"), "-q"]) == 2
    assert capsys.readouterr().err.splitlines() == [f"rsm optimise: error: --overlay {tmp_path / 'ov.jpg'} must end in .png"]
