"""The validation table is produced (coarse fidelity and a subset, to stay fast)."""
import json
import re

import pandas as pd
import pytest

from rsm.cli import main
from rsm.reference import read_table


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("val") / "solver_validation.json"
    code = main(["validate", "-o", str(out), "--fidelity", "coarse", "--angle-step", "45", "--table6-limit", "3",
                 "--no-sensitivity"])
    assert code == 0
    return out


def test_validate_writes_json_markdown_csv_and_curves(report):
    folder = report.parent
    for name in ("solver_validation.json", "solver_validation.md", "solver_validation.csv",
                 "solver_force_angle_pull_only.png", "solver_force_angle_twist_only.png"):
        assert (folder / name).stat().st_size > 100, name
    data = json.loads(report.read_text())
    assert data["command"][:2] == ["rsm", "validate"] or data["command"][0] == "rsm"
    assert "rsm_version" in data and data["fidelity"] == "coarse"


def test_every_target_has_a_pass_or_miss_against_the_lab_means(report):
    data = json.loads(report.read_text())
    targets = {t["target"]: t for t in data["targets"]}
    assert len(targets) == 5
    lab = read_table("measurements.csv")
    lab0 = float(lab[(lab.angle_deg.astype(str) == "0") & (lab.quantity == "max_force")
                     & lab.test.str.contains("lab")].value.iloc[0])
    t0 = targets["peak force at 0 deg within 10% of the lab mean"]
    assert t0["reference"] == lab0
    assert t0["pass"] == (abs(t0["ours"] / lab0 - 1) <= 0.10)
    assert all(isinstance(t["pass"], bool) for t in targets.values())
    md = report.with_suffix(".md").read_text()
    targets_section = md.split("## Targets")[1].split("\n## ")[0]
    assert len(re.findall(r"\|\s*(?:pass|\*\*miss\*\*)\s*\|$", targets_section, re.M)) == 5
    for t in targets.values():
        if not t["pass"]:
            assert f"MISS: {t['target']}" in md


def test_table6_rows_sit_beside_the_papers_with_rms_and_largest_difference(report):
    data = json.loads(report.read_text())
    rows = data["table6"]["rows"]
    paper = read_table("table6_runs.csv")
    assert [r["paper_force_N"] for r in rows] == list(paper.force_N[:3])
    s = data["table6"]["summary"]["force_N"]
    diffs = [r["ours_force_N"] - r["paper_force_N"] for r in rows]
    assert s["rms"] == pytest.approx((sum(d * d for d in diffs) / 3) ** 0.5)
    assert s["max_abs"] == pytest.approx(max(abs(d) for d in diffs))
    csv = pd.read_csv(report.with_suffix(".csv"))
    assert {"target", "pull_only", "twist_only", "table6"} <= set(csv.section)


def test_verification_solves_every_case_at_every_fidelity_and_step_scale(report):
    from rsm.validation.verification import CASES, STEP_SCALES
    from solver.interface import FIDELITIES

    ver = json.loads(report.read_text())["verification"]
    assert len(ver["runs"]) == len(CASES) * len(FIDELITIES) * len(STEP_SCALES)
    assert all(r["status"] == "ok" for r in ver["runs"])
    assert len(ver["summary"]) == len(CASES) * len(FIDELITIES)
    assert [c["pass"] for c in ver["analytic"]] == [True] * 4


def test_halving_the_step_moves_force_and_time_by_under_half_a_percent(report):
    # the step sensitivity the README and the same-answers regression rely on
    for row in json.loads(report.read_text())["verification"]["summary"]:
        assert row["step_change_force"] < 0.005 and row["step_change_time"] < 0.005, row


def test_the_energy_balance_error_shrinks_with_the_step(report):
    # second order in the step: each halving about quarters it (from 0.03% to 0.7% at s = 1)
    runs = json.loads(report.read_text())["verification"]["runs"]
    for case in {(r["angle_deg"], r["pull_mm_s"], r["twist_rad_s"]) for r in runs}:
        for fid in ("default", "fine"):
            err = [r["relative_balance_error"] for r in runs if (r["angle_deg"], r["pull_mm_s"], r["twist_rad_s"]) == case
                   and r["fidelity"] == fid]
            assert err[-1] < err[0] / 4, (case, fid, err)


def test_the_markdown_names_the_finest_mesh_as_the_reference(report):
    md = report.with_suffix(".md").read_text()
    section = md.split("## Verification")[1].split("## Notes")[0]
    fine_rows = [line for line in section.splitlines() if "| fine " in line]
    assert len(fine_rows) == 4 and all(line.count("| reference") == 2 for line in fine_rows)
    assert section.count("| reference") == 8 and "**miss**" not in section


def test_validate_can_take_table6_results_from_rsm_run(tmp_path):
    runs = tmp_path / "results.csv"
    pd.DataFrame({"angle_deg": [0, 0], "pull_mm_s": [10, 0], "twist_rad_s": [0, 3.14], "force_N": [25.0, None],
                  "time_s": [0.6, None], "status": ["ok", "failed"]}).to_csv(runs, index=False)
    out = tmp_path / "v.json"
    code = main(["validate", "-o", str(out), "--fidelity", "coarse", "--angle-step", "90", "--runs", str(runs),
                 "--no-sensitivity", "--no-verification"])
    assert code == 0
    t6 = json.loads(out.read_text())["table6"]
    assert t6["source"] == "rsm run results" and len(t6["rows"]) == 36
    assert t6["rows"][0]["ours_force_N"] == 25.0 and t6["rows"][1]["status"] == "failed"
    assert t6["summary"]["force_N"]["n"] == 1


def test_validate_refuses_a_runs_file_without_the_responses(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("angle_deg,pull_mm_s\n0,1\n")
    code = main(["validate", "-o", str(tmp_path / "v.json"), "--runs", str(bad)])
    assert code == 2 and "missing columns" in capsys.readouterr().err


@pytest.mark.parametrize("suffix", [".md", ".csv"])
def test_validate_does_not_overwrite_an_unrelated_file_beside_its_json(tmp_path, capsys, suffix):
    other = tmp_path / f"validation{suffix}"
    other.write_text("mine\n")
    code = main(["validate", "-o", str(tmp_path / "validation.json"), "--fidelity", "coarse"])
    assert code == 2 and "--force" in capsys.readouterr().err
    assert other.read_text() == "mine\n" and not (tmp_path / "validation.json").exists()


def test_validate_does_not_overwrite_an_unrelated_file(tmp_path, capsys):
    other = tmp_path / "notes.json"
    other.write_text('{"mine": 1}')
    code = main(["validate", "-o", str(other), "--fidelity", "coarse"])
    assert code == 2 and "--force" in capsys.readouterr().err
    assert other.read_text() == '{"mine": 1}'
