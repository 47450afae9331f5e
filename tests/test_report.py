"""rsm report: the study report reads the study's files, compares them with the paper, and
still reports when pieces are missing or runs failed.

The fixture study is made with the real ``rsm design`` and ``rsm fit``; the solver's results
are the paper's Table 6 scaled by a known factor per run (so every expected number can be
computed here), and the optimise / diagnose / validate JSON follow the documented forms.
"""
from __future__ import annotations

import hashlib
import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from rsm import reference
from rsm.cli import main as rsm_main
from rsm.diagnose.result import Diagnosis, EffectCoefficient, EffectRecord, ErrorSummary
from rsm.diagnose.result import TestResult as DiagnosisTest
from rsm.fit.model import load_models
from rsm.optimise.record import OptimisationRecord
from rsm.report import build_report, load_study, render_html, render_markdown, write_report
from rsm.report import misprints
from rsm.report.compare import design_table, fit_statistics_table

SECTIONS = ("summary", "design", "anova", "equations", "diagnostics", "surfaces", "optimisation", "validation",
            "diagnosis", "calibrated_runs", "calibrated_optima", "confirmation", "retention", "provenance")


def scale_of(run: int) -> float:
    """Our fake solver's response = paper's response x this (deterministic, run-dependent)."""
    return 1.0 + 0.08 * math.sin(run)


def _solution(models, point: dict, overall: float, source: str) -> dict:
    x = np.array([[point[f.name] for f in next(iter(models.values())).factors]])
    responses = {}
    for name, m in models.items():
        p = m.predict_intervals(x)
        responses[name] = {"mean": float(p.mean[0]), "ci_low": float(p.ci_low[0]), "ci_high": float(p.ci_high[0]),
                           "pi_low": float(p.pi_low[0]), "pi_high": float(p.pi_high[0])}
    return {"factors": dict(point), "responses": responses,
            "desirability": {"individual": {n: overall for n in models}, "overall": overall},
            "flags": {"on_bound": ["pull_mm_s=low"], "on_constraint": [], "outside_design": False},
            "source": source}


def make_study(root: Path, n_failed: int = 0, with_diagnosis: bool = True, real_commands: bool = False) -> Path:
    """A complete study folder in ``root`` (see the module docstring). With ``real_commands``
    the optimisations and the diagnosis are made by ``rsm optimise`` and ``rsm diagnose``."""
    root.mkdir(parents=True, exist_ok=True)
    design = root / "designs" / "bao2024.csv"
    assert rsm_main(["design", "--preset", "bao2024", "-o", str(design)]) == 0
    paper = reference.read_table("table6_runs.csv")
    d = pd.read_csv(design)
    res = d.copy()
    res["force_N"] = [paper.loc[i, "force_N"] * scale_of(int(r)) for i, r in enumerate(d["run"])]
    res["time_s"] = [paper.loc[i, "time_s"] * scale_of(int(r)) for i, r in enumerate(d["run"])]
    res["status"] = "ok"
    res["run_key"] = [hashlib.sha256(f"run-{r}".encode()).hexdigest() for r in d["run"]]
    (root / "results").mkdir(exist_ok=True)
    results = root / "results" / "bao2024.csv"
    res.to_csv(results, index=False)
    shutil.copy(design.with_name("bao2024.factors.json"), results.with_name("bao2024.factors.json"))
    reports = root / "reports"
    common = ["--factors", "angle_deg,pull_mm_s,twist_rad_s", "--response", "force_N", "--response", "time_s", "-q"]
    assert rsm_main(["fit", str(results), *common, "--json", str(reports / "fit.json")]) == 0
    assert rsm_main(["fit", str(reference.reference_path("table6_runs.csv")), *common, "--range",
                     "twist_rad_s=0:3.14", "--json", str(reports / "paper_fit.json")]) == 0
    if n_failed:  # failures after the fit: the fit file stays valid, the results show them
        for i in range(n_failed):
            res.loc[i, ["force_N", "time_s"]] = np.nan
            res.loc[i, "status"] = "failed"
        res["reason"] = ["Newton iteration did not converge" if s == "failed" else "" for s in res["status"]]
        res.to_csv(results, index=False)
    run_doc = {"command": ["rsm", "run", "designs/bao2024.csv", "-o", "results/bao2024.csv"], "rsm_version": "0.1.0",
               "solver_version": "0.1.0", "fidelity": "default", "runs": 36, "solved": 36 - n_failed, "reused": 0,
               "failed": n_failed, "statuses": {"ok": 36 - n_failed, "failed": n_failed}, "wall_s": 12.5}
    (reports / "run.json").write_text(json.dumps(run_doc))
    t10 = reference.read_table("table10_optimum.csv").iloc[0]
    t10_point = {k: float(t10[k]) for k in ("angle_deg", "pull_mm_s", "twist_rad_s")}
    for name, fit in (("optimise", "fit"), ("paper_optimise", "paper_fit")):
        if real_commands:
            assert rsm_main(["optimise", str(reports / f"{fit}.json"), "--goal", "force_N=min:5:15", "--goal",
                             "time_s=min:0.7:1.3", "--at", ",".join(f"{k}={v}" for k, v in t10_point.items()),
                             "--json", str(reports / f"{name}.json"), "--report-dir", str(reports),
                             "--name", name]) == 0
            continue
        models = load_models(reports / f"{fit}.json")
        doc = {"command": ["rsm", "optimise", f"reports/{fit}.json", "--goal", "force_N=min:5:15"],
               "rsm_version": "0.1.0",
               "solutions": [_solution(models, {"angle_deg": 55.0, "pull_mm_s": 0.0, "twist_rad_s": 1.2}, 0.8, "search"),
                             _solution(models, {"angle_deg": 62.0, "pull_mm_s": 0.0, "twist_rad_s": 1.5}, 0.7, "search")],
               "at": [_solution(models, t10_point, 0.5, "at")]}
        (reports / f"{name}.json").write_text(json.dumps(doc))
    if with_diagnosis and real_commands:
        assert rsm_main(["diagnose", str(reference.reference_path("table6_runs.csv")), "--factors",
                         "angle_deg,pull_mm_s,twist_rad_s", "--response", "force_N", "--response", "time_s",
                         "--order-column", "order", "--range", "twist_rad_s=0:3.14", "--seed", "1",
                         "--json", str(reports / "diagnose.json"), "--report-dir", str(reports)]) == 0
    elif with_diagnosis:
        effect = EffectRecord("term", "angle_deg^2:pull_mm_s", "angle_deg^2:pull_mm_s",
                              term={"angle_deg": 2, "pull_mm_s": 1}, p_adjusted=0.012, selection_frequency=0.9,
                              coefficients=(EffectCoefficient("angle_deg^2:pull_mm_s", 1.25, 0.43, 0.4, 2.1),))
        block = Diagnosis("force_N", "refit", "quadratic", 36, (DiagnosisTest("ramsey_reset", 3.2, "1, 25", 0.04, 0.08),),
                          True, (effect,), (), (), (), (), ErrorSummary(1.60, 2.20, 150.0), ErrorSummary(1.20, 1.70, 110.0),
                          "added angle_deg^2:pull_mm_s", 5, 20, 0.05).to_dict()
        optimum = {"base": {"factors": {"angle_deg": 70.0, "pull_mm_s": 10.0, "twist_rad_s": 0.5},
                            "predicted": {"force_N": 9.7, "time_s": 0.7}, "desirability": 0.73, "on_bound": []},
                   "corrected": {"factors": {"angle_deg": 61.0, "pull_mm_s": 10.0, "twist_rad_s": 1.4},
                                 "predicted": {"force_N": 7.6, "time_s": 0.7}, "desirability": 0.86, "on_bound": []},
                   "at": [], "notes": ["force_N: added term held in the model"]}
        doc = {"command": ["rsm", "diagnose", "table6.csv", "--response", "force_N"], "rsm_version": "0.1.0",
               "responses": {"force_N": block}, "optimum": optimum}
        (reports / "diagnose.json").write_text(json.dumps(doc))
    if real_commands:  # a cheap validation: coarse, 3 angles, 2 Table 6 runs, no sensitivity runs
        assert rsm_main(["validate", "-o", str(reports / "solver_validation.json"), "--fidelity", "coarse",
                         "--no-sensitivity", "--no-verification", "--angle-step", "45", "--table6-limit", "2"]) == 0
        return root
    angles = list(range(0, 91, 10))
    curve = lambda f, t: [{"angle_deg": float(a), "status": "ok", "force_N": f(a), "peak_torque_Nmm": t(a)}
                          for a in angles]
    val = {"command": ["rsm", "validate", "-o", "reports/solver_validation.json"], "rsm_version": "0.1.0",
           "targets": [{"target": "peak force at 0 deg within 10% of the lab mean", "ours": 23.0, "reference": 24.6,
                        "unit": "N", "relative_difference": 23.0 / 24.6 - 1, "tolerance": 0.1, "pass": True},
                       {"target": "minimum of the pull-only force-angle curve between 50 and 70 deg", "ours": 90.0,
                        "reference": 60.0, "unit": "deg", "relative_difference": None, "tolerance": None,
                        "pass": False}],
           "pure_pull": [{"angle_deg": 0, "pull_mm_s": 5.0, "force_N": 23.0, "failure_displacement_mm": 5.0,
                          "lab_force_N": 24.6, "lab_failure_displacement_mm": 1.6, "orchard_mean_force_N": 25.0,
                          "paper_sim_force_N": 25.05, "paper_sim_failure_displacement_mm": 1.62}],
           "force_angle": {"pull_only": {"pull_mm_s": 5.0, "ours": curve(lambda a: 20 - 0.1 * a, lambda a: 40.0)},
                           "twist_only": {"twist_rad_s": 1.57, "ours": curve(lambda a: 5 + 0.05 * a, lambda a: 45.0)}},
           "table6": {"source": "rsm run results", "summary": {"force_N": {"n": 36, "rms": 1.0, "rms_relative": 0.05,
                                                                           "signed_at_max": -2.0, "max_at_order": 3}}},
           "sensitivity": [{"parameter": "viscosity_s", "value": 0.001, "angle_deg": 0, "force_N": 24.0}],
           "notes": ["MISS: minimum of the pull-only force-angle curve between 50 and 70 deg."],
           "verification": {"analytic": [{"check": "energy balance", "ours": 0.004, "low": 0.0, "high": 0.01,
                                          "unit": "of the work", "pass": True}],
                            "summary": [{"angle_deg": 0.0, "pull_mm_s": 5.0, "twist_rad_s": 0.0, "fidelity": "coarse",
                                         "force_N": 24.3, "step_change_force": 0.0007, "mesh_change_force": 0.0114}]},
           "params": {"viscosity_s": 1e-4, "mixed_mode_law": "power"}}
    (reports / "solver_validation.json").write_text(json.dumps(val))
    return root


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory) -> Path:
    return make_study(tmp_path_factory.mktemp("study"))


@pytest.fixture(scope="module")
def report(study_dir):
    return build_report(load_study(study_dir), figures=False)


def _row(table, first: str):
    return next(r for r in table.rows if r[0].text == first)


def test_report_has_every_section_in_order(report):
    assert [s.key for s in report.sections] == list(SECTIONS)
    html = render_html(report)
    for key in SECTIONS:
        assert f'data-section="{key}"' in html


def test_complete_study_lists_nothing_missing(report):
    assert report.missing == ()
    assert report.warnings == ()


def test_design_table_shows_paper_ours_and_relative_difference(study_dir):
    table, summary = design_table(load_study(study_dir))
    paper = reference.read_table("table6_runs.csv")
    assert summary["n_matched"] == 36 and summary["n_failed"] == 0
    for i in (0, 9, 35):
        row = table.rows[i]
        run = int(paper.loc[i, "order"])
        paper_f = paper.loc[i, "force_N"]
        ours_f = paper_f * scale_of(run)
        # columns: run, 3 factors, force paper/ours/Δ, time paper/ours/Δ, status
        assert float(row[4].text) == pytest.approx(paper_f, rel=1e-3)
        assert float(row[5].text) == pytest.approx(ours_f, rel=1e-3)
        assert row[6].text == f"{100 * (scale_of(run) - 1):+.1f}%"
        assert row[9].text == f"{100 * (scale_of(run) - 1):+.1f}%"
        assert row[10].text == "ok"


def test_changing_one_result_changes_the_report(tmp_path):
    root = make_study(tmp_path / "s")
    before = render_markdown(build_report(load_study(root), figures=False))
    results = root / "results" / "bao2024.csv"
    frame = pd.read_csv(results)
    frame.loc[9, "force_N"] = 31.25          # run 10 (paper: 15.12 N)
    frame.to_csv(results, index=False)
    after = render_markdown(build_report(load_study(root), figures=False))
    assert before != after
    line = next(l for l in after.splitlines() if re.match(r"\|\s*10\s*\|", l))
    paper_f = reference.read_table("table6_runs.csv").loc[9, "force_N"]
    assert "31.25" in line
    assert f"{100 * (31.25 - paper_f) / paper_f:+.1f}%" in line
    assert "31.25" not in before


def test_refit_of_table6_reproduces_printed_r2_with_zero_difference(report):
    table = fit_statistics_table(load_study_of(report), "force_N")
    row = _row(table, "R²")
    # statistic | Table 7 | refit | Δ | ours | Δ
    assert row[1].text == "0.9" and row[2].text == "0.9" and row[3].text in ("+0.0%", "-0.0%")
    cv = _row(table, "C.V. %")
    assert "misprint" in cv[1].cls and cv[1].title      # printed 14.68, data give 17.05


def load_study_of(report):
    return load_study(report.study_root)


def test_every_paper_column_is_followed_by_ours_and_a_relative_difference(report):
    """Acceptance 3: each column of the paper's values is followed by (ours, Δ) pairs."""
    paper_heads = re.compile(r"^(Table \d+|Eq\. \(\d+\)|paper)$")
    compared = 0
    for section in report.sections:
        for t in section.tables:
            cols = list(t.columns)
            for i, c in enumerate(cols):
                if not paper_heads.match(c):
                    continue
                pairs, j = 0, i + 1
                while j + 1 < len(cols) and cols[j + 1] == "Δ" and not paper_heads.match(cols[j]):
                    pairs, j = pairs + 1, j + 2
                assert pairs >= 1, (t.title, cols)
                compared += 1
            assert all(i >= 2 for i, c in enumerate(cols) if c == "Δ"), t.title
    # design (2), ANOVA (4 x 2), fit statistics (2), coefficients (2), optimum, Table 10 point (2), validation
    assert compared >= 18


def test_delta_cells_hold_the_relative_difference_of_their_row(report):
    study = load_study_of(report)
    table = fit_statistics_table(study, "time_s")
    for row in table.rows:
        paper, refit, d_refit = row[1].text, row[2].text, row[3].text
        if paper != "—" and refit != "—":
            expected = 100 * (float(refit) - float(paper)) / abs(float(paper))
            assert float(d_refit.rstrip("%")) == pytest.approx(expected, abs=0.15 + 0.002 * abs(expected))


def test_failed_runs_are_reported_with_their_status_and_reason(tmp_path):
    root = make_study(tmp_path / "f", n_failed=2)
    rep = build_report(load_study(root), figures=False)
    design = rep.section("design").tables[0]
    failed = [r for r in design.rows if r[-1].text == "failed"]
    assert len(failed) == 2
    assert all(r[-1].title == "Newton iteration did not converge" and r[5].text == "—" for r in failed)
    assert any("2 of our runs" in n for n in design.notes)
    assert "failed 2" in render_markdown(rep)


def test_missing_diagnosis_is_named_and_the_rest_still_reports(tmp_path):
    root = make_study(tmp_path / "m", with_diagnosis=False)
    out = write_report(root, root / "reports" / "index.html", figures=False)
    rep = out.report
    assert [m.piece for m in rep.missing] == ["diagnose"]
    diag = rep.section("diagnosis")
    assert any("Missing: the closed-loop diagnosis" in b.text for b in diag.blocks if b.kind == "paragraph")
    assert rep.section("anova").tables, "the other sections still have their tables"
    assert "rsm diagnose" in out.html_path.read_text()


def test_empty_folder_gives_a_report_listing_every_piece_missing(tmp_path, capsys):
    out = tmp_path / "reports" / "index.html"
    assert rsm_main(["report", "--study", str(tmp_path), "-o", str(out), "--json", "-"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert {m["piece"] for m in summary["missing"]} == {"design", "results", "validation", "run", "fit",
                                                        "paper_fit", "optimise", "paper_optimise", "diagnose"}
    assert out.exists() and out.with_suffix(".md").exists()
    assert summary["sections"] == list(SECTIONS)


def test_unreadable_fit_file_is_reported_not_fatal(tmp_path):
    root = tmp_path / "bad"
    (root / "reports").mkdir(parents=True)
    (root / "reports" / "fit.json").write_text("{not json")
    rep = build_report(load_study(root), figures=False)
    fit_missing = [m for m in rep.missing if m.piece == "fit"]
    assert fit_missing and fit_missing[0].reason.startswith("unreadable")


def test_fit_file_of_an_unexpected_form_loses_only_its_own_parts(tmp_path):
    root = tmp_path / "odd"
    (root / "reports").mkdir(parents=True)
    (root / "reports" / "fit.json").write_text(json.dumps({"responses": {"force_N": {"anova": "oops",
                                                                                     "diagnostics": [1, 2]}}}))
    rep = build_report(load_study(root))
    assert [s.key for s in rep.sections] == list(SECTIONS)
    fit = next(m for m in rep.missing if m.piece == "fit")
    assert fit.reason.startswith("not a fit rsm wrote"), "the file is named as unreadable, with why"
    assert any("not a fit rsm wrote" in b.text for b in rep.section("anova").blocks if b.kind == "paragraph")


def test_misprints_listed_in_the_readme_are_marked(report):
    anova_time = next(t for t in report.section("anova").tables if t.key == "anova-time_s")
    cor_total = _row(anova_time, "cor_total")
    marked = [c for c in cor_total if "misprint" in c.cls]
    assert len(marked) == 1 and "Cor Total" in marked[0].title


def test_printed_anova_consistency_check_flags_only_contradicting_cells():
    flagged = misprints.anova_inconsistencies(reference.read_table("table7_anova_force.csv"))
    assert ("pull_mm_s:twist_rad_s", "F") in flagged        # printed 1.32, its MS ratio is 1.13
    assert ("twist_rad_s^2", "p") in flagged                # printed 0.386, F = 0.032 gives 0.86
    assert ("model", "F") not in flagged and ("angle_deg:pull_mm_s", "F") not in flagged
    flagged8 = misprints.anova_inconsistencies(reference.read_table("table8_anova_time.csv"))
    assert ("cor_total", "sum_sq") in flagged8


def test_table10_point_is_evaluated_with_each_model(report):
    t = next(t for t in report.section("optimisation").tables if t.key == "table10-point")
    study = load_study_of(report)
    t10 = reference.read_table("table10_optimum.csv").iloc[0]
    m = load_models(study.paper_fit.path)["time_s"]
    pred = float(m.predict([[t10.angle_deg, t10.pull_mm_s, t10.twist_rad_s]])[0])
    row = _row(t, "refit of Table 6")
    assert float(row[6].text) == pytest.approx(pred, rel=1e-3)
    assert row[7].text == f"{100 * (pred - t10.time_s) / t10.time_s:+.1f}%"
    assert "misprint" in row[5].cls


def test_diagnosis_shows_error_before_and_after(report):
    t = next(t for t in report.section("diagnosis").tables if t.key == "diagnose-error")
    rmse = next(r for r in t.rows if r[1].text == "rmse")
    assert (rmse[2].text, rmse[3].text, rmse[4].text) == ("1.6", "1.2", "-25.0%")


def test_diagnosis_optimum_sits_next_to_table10(report):
    t = next(t for t in report.section("diagnosis").tables if t.key == "diagnose-optimum")
    angle = _row(t, "angle (°)")
    t10 = reference.read_table("table10_optimum.csv").iloc[0]
    assert float(angle[1].text) == pytest.approx(t10.angle_deg, rel=1e-3)
    assert (angle[2].text, angle[4].text) == ("70", "61")
    assert angle[5].text == f"{100 * (61.0 - t10.angle_deg) / t10.angle_deg:+.1f}%"


def test_validation_targets_show_paper_ours_difference_and_result(report):
    t = next(t for t in report.section("validation").tables if t.key == "validation-targets")
    row = t.rows[0]
    assert [c.text for c in row[1:4]] == ["24.6", "23", f"{100 * (23.0 / 24.6 - 1):+.1f}%"]
    assert row[-1].text == "pass" and t.rows[1][-1].text == "MISS"


def test_validation_shows_the_verification_checks_and_the_mesh_and_step_convergence(report):
    tables = {t.key: t for t in report.section("validation").tables}
    checks, convergence = tables["validation-verification"], tables["validation-convergence"]
    assert "energy balance" in [c.text for c in checks.rows[0]]
    assert "mesh_change_force" in convergence.columns and len(convergence.rows) == 1


def test_provenance_has_versions_commands_and_run_keys(report, study_dir):
    prov = report.section("provenance")
    versions = {r[0].text: r[1].text for r in next(t for t in prov.tables if t.key == "versions").rows}
    import importlib.metadata as md
    assert versions["numpy"] == md.version("numpy")
    assert "solver.SOLVER_VERSION" in versions
    commands = next(t for t in prov.tables if t.key == "commands")
    fit_row = _row(commands, "fit")
    assert fit_row[2].text.startswith("rsm fit ") and "--json" in fit_row[2].text
    keys = next(t for t in prov.tables if t.key == "run-keys")
    frame = pd.read_csv(study_dir / "results" / "bao2024.csv")
    assert [r[1].text for r in keys.rows] == list(frame["run_key"])


def test_markdown_twin_has_the_same_tables(report):
    md = render_markdown(report)
    n_tables = sum(len(s.tables) for s in report.sections)
    assert md.count("\n### ") >= n_tables
    separators = [l for l in md.splitlines() if re.fullmatch(r"\|(\s*:?-{3,}:?\s*\|)+", l)]
    assert len(separators) >= n_tables


def test_cli_rejects_a_study_folder_that_does_not_exist(tmp_path, capsys):
    assert rsm_main(["report", "--study", str(tmp_path / "nope")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("rsm report: error:") and len(err.splitlines()) == 1


def test_cli_rejects_an_output_that_is_not_html(tmp_path, capsys):
    assert rsm_main(["report", "--study", str(tmp_path), "-o", str(tmp_path / "r.pdf")]) == 2
    assert "must end in .html" in capsys.readouterr().err


def test_rerun_replaces_its_own_report_but_not_another_file(tmp_path, capsys):
    out = tmp_path / "reports" / "index.html"
    args = ["report", "--study", str(tmp_path), "-o", str(out), "--no-figures"]
    assert rsm_main(args) == 0
    assert rsm_main(args) == 0, "an earlier rsm report is replaced"
    other = tmp_path / "notes.html"
    other.write_text("<html>my notes</html>")
    assert rsm_main(["report", "--study", str(tmp_path), "-o", str(other), "--no-figures"]) == 2
    assert "use --force" in capsys.readouterr().err
    assert other.read_text() == "<html>my notes</html>"
    assert rsm_main(["report", "--study", str(tmp_path), "-o", str(other), "--no-figures", "--force"]) == 0
    assert "rsm report" in other.read_text()


def test_json_summary_file_records_the_command(tmp_path):
    summary_path = tmp_path / "reports" / "report.json"
    args = ["report", "--study", str(tmp_path), "-o", str(tmp_path / "reports" / "index.html"), "--no-figures",
            "--json", str(summary_path)]
    assert rsm_main(args) == 0
    doc = json.loads(summary_path.read_text())
    assert doc["command"][:2] == ["rsm", "report"] and "--json" in doc["command"]
    assert doc["figures"] == 0 and doc["tables"] > 5


def test_optimisers_png_is_embedded_as_it_is(study_dir, tmp_path):
    from rsm.report.context import ReportStudy
    from rsm.report.sections import optimisation
    study = load_study(study_dir)
    png = (study_dir / "reports" / "paper_optimise_desirability.png")
    from rsm.report.plots import contour_map
    xx, yy = np.meshgrid([0.0, 1.0], [0.0, 1.0])
    png.write_bytes(contour_map(xx, yy, xx + yy, "x", "y", "z", "t"))
    doc = json.loads(study.paper_optimise.path.read_text())
    doc["plot"] = str(png)
    piece = type(study.paper_optimise)(study.paper_optimise.path, doc, OptimisationRecord.from_dict(doc))
    from dataclasses import replace
    sec = optimisation.build(ReportStudy(replace(study, paper_optimise=piece), figures=True))
    figs = [f for f in sec.figures if "refit" in f.key]
    assert len(figs) == 1 and figs[0].png == png.read_bytes()


def test_d_contour_is_computed_when_the_optimiser_drew_none(study_dir):
    from dataclasses import replace
    from rsm.report.context import ReportStudy
    from rsm.report.sections import optimisation
    study = load_study(study_dir)
    doc = json.loads(study.optimise.path.read_text())
    doc.update(fit_path=str(study.fit.path), plot_factors=["angle_deg", "pull_mm_s"],
               goals=[{"name": "force_N", "on": "response", "goal": "minimize", "lower": 5.0, "upper": 15.0,
                       "weight": 1.0, "importance": 3},
                      {"name": "time_s", "on": "response", "goal": "minimize", "lower": 0.7, "upper": 1.3,
                       "weight": 1.0, "importance": 3}])
    piece = type(study.optimise)(study.optimise.path, doc, OptimisationRecord.from_dict(doc))
    ctx = ReportStudy(replace(study, optimise=piece), figures=True)
    sec = optimisation.build(ctx)
    warnings = ctx.warnings
    computed = [f for f in sec.figures if f.key.endswith("-computed") and "our runs" in f.key]
    assert warnings == [] and len(computed) == 1 and computed[0].png.startswith(b"\x89PNG")


def test_force_angle_curves_are_read_from_the_validation_file(study_dir):
    from rsm.report.curves import our_curves
    curves = our_curves(load_study(study_dir).validation.result)
    assert [c["label"] for c in curves] == ["pull only at pull (mm/s) 5", "twist only at twist (rad/s) 1.57"]
    assert curves[0]["force_N"][:2] == [20.0, 19.0] and curves[0]["torque_Nmm"][0] == 40.0


# --- broken files of the calibrated and retention studies, and a results CSV cut short ------------------

@pytest.fixture(scope="module")
def demo_study_dir(tmp_path_factory) -> Path:
    from demo_extras import add_demo_studies
    return add_demo_studies(make_study(tmp_path_factory.mktemp("demo_study")))


def _broken_copy(demo_study_dir: Path, tmp_path: Path, edit) -> Path:
    root = tmp_path / "study"
    shutil.copytree(demo_study_dir, root)
    edit(root)
    return root


def _paragraphs(rep, key: str) -> str:
    return " ".join(b.text for b in rep.section(key).blocks if getattr(b, "kind", "") == "paragraph")


def test_an_empty_calibrated_fit_is_a_missing_paragraph_and_in_the_missing_list(demo_study_dir, tmp_path):
    root = _broken_copy(demo_study_dir, tmp_path, lambda r: (r / "reports" / "calibrated_fit.json").write_text(""))
    rep = build_report(load_study(root), figures=False)
    entry = next(m for m in rep.missing if m.piece == "calibrated_fit")
    assert entry.path == "reports/calibrated_fit.json" and entry.reason.startswith("unreadable")
    assert "rsm fit results/bao2024_calibrated.csv" in entry.hint
    assert "Missing: the calibrated fit" in _paragraphs(rep, "calibrated_optima")


@pytest.mark.parametrize("target, piece", [("optimise.json", "optimise"),
                                           ("calibrated_optimise.json", "calibrated_optimise")])
def test_another_commands_json_in_place_of_an_optimisation_is_named_as_its_output(demo_study_dir, tmp_path, target,
                                                                                 piece):
    root = _broken_copy(demo_study_dir, tmp_path, lambda r: shutil.copy(r / "reports" / "solver_validation.json",
                                                                      r / "reports" / target))
    rep = build_report(load_study(root), figures=False)
    entry = next(m for m in rep.missing if m.piece == piece)
    assert entry.reason == "written by 'rsm validate', not by 'rsm optimise'"
    words = _paragraphs(rep, "calibrated_optima")
    assert f"reports/{target}: written by 'rsm validate', not by 'rsm optimise'" in words
    assert "lists no solution" not in words


def _drop_force(root: Path):
    res = root / "results" / "bao2024.csv"
    pd.read_csv(res).drop(columns="force_N").to_csv(res, index=False)


def test_a_results_csv_without_a_response_column_is_flagged_missing_that_column(demo_study_dir, tmp_path):
    rep = build_report(load_study(_broken_copy(demo_study_dir, tmp_path, _drop_force)), figures=False)
    entry = next(m for m in rep.missing if m.piece == "results")
    assert entry.reason == "no force_N column (of force_N, time_s)"
    assert "results/bao2024.csv: no force_N column" in _paragraphs(rep, "design")


def _keep_lines(path: str, n: int):
    def edit(root: Path):
        f = root / path
        f.write_text("".join(f.read_text().splitlines(keepends=True)[:n]))
    return edit


@pytest.mark.parametrize("edit, piece, reason", [
    (_keep_lines("results/bao2024.csv", 1), "results", "no rows (only a header)"),
    (_keep_lines("results/bao2024.csv", 16), "results", "15 runs for the design's 36 (cut short?)"),
    (_keep_lines("results/bao2024_calibrated.csv", 1), "calibrated_results", "no rows (only a header)"),
    (lambda r: (r / "results" / "retention.csv").write_text("run,angle_deg\n1,45\n"), "retention",
     "no n_picked, retention_rate columns (of n_picked, retention_rate)"),
])
def test_a_header_only_or_cut_short_results_csv_is_named_missing_not_shrunk(demo_study_dir, tmp_path, edit, piece,
                                                                           reason):
    rep = build_report(load_study(_broken_copy(demo_study_dir, tmp_path, edit)), figures=False)
    assert [m.reason for m in rep.missing if m.piece == piece] == [reason]


def test_the_json_summary_lists_a_broken_demo_file_as_missing(demo_study_dir, tmp_path):
    root = _broken_copy(demo_study_dir, tmp_path, lambda r: (r / "reports" / "calibrated_fit.json").write_text(""))
    assert rsm_main(["report", "--study", str(root), "--no-figures", "--json", str(tmp_path / "s.json")]) == 0
    summary = json.loads((tmp_path / "s.json").read_text())
    assert [m["piece"] for m in summary["missing"]] == ["calibrated_fit"]


def test_report_help_names_every_file_of_the_layout_it_reads_and_that_it_compares_with_the_paper(capsys):
    from rsm.report.bao2024 import LAYOUT

    with pytest.raises(SystemExit) as done:
        rsm_main(["report", "--help"])
    assert done.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    for path, pattern, _ in LAYOUT.values():
        assert path in text
        assert pattern is None or pattern in text
    assert "a study over other factors" in text and "reported on its own" in text and "--paper" in text
