"""rsm report on a study of the user's own: a design over other factors than the paper's (angle and
stalk length, say) is another experiment, so its report shows its own runs, ANOVA, equations,
surfaces and optimum without the paper's Tables 6-11 beside them; a study over the paper's factors
is still set beside the paper, and ``--paper`` chooses either way.

The study is made with the real ``rsm design``, ``rsm fit`` and ``rsm optimise``; its responses
are a known quadratic of the two factors plus seeded noise, so no solver runs.
"""
from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from rsm.cli import main as rsm_main
from rsm.fit import FitResult
from rsm.report import build_report, load_study, render_markdown
from rsm.report.build import OWN_TITLE
from rsm.report.scope import compares_paper
from test_report import make_study

FACTORS = ("angle_deg:30:90", "stalk_length_mm:15:35")


def make_own_study(root: Path, optimise: bool = True) -> Path:
    """A CCD over angle and stalk length with responses from a known quadratic (seed 0)."""
    root.mkdir(parents=True, exist_ok=True)
    design = root / "designs" / "stalk.csv"
    args = ["design", "--type", "ccd", "--face", "faced", "--center", "3", "-o", str(design)]
    for f in FACTORS:
        args += ["--factor", f]
    assert rsm_main(args) == 0
    d = pd.read_csv(design)
    rng = np.random.default_rng(0)
    a, s = d["angle_deg"].to_numpy(float), d["stalk_length_mm"].to_numpy(float)
    res = d.copy()
    res["force_N"] = 12 - 0.2 * a + 0.3 * s + 0.0015 * a ** 2 + rng.normal(0, 0.2, len(d))
    res["time_s"] = 0.2 + 0.01 * s + 0.002 * a + rng.normal(0, 0.01, len(d))
    res["status"] = "ok"
    res["run_key"] = [f"{i:064x}" for i in range(len(d))]
    results = root / "results" / "stalk.csv"
    results.parent.mkdir(exist_ok=True)
    res.to_csv(results, index=False)
    shutil.copy(design.with_name("stalk.factors.json"), results.with_name("stalk.factors.json"))
    reports = root / "reports"
    assert rsm_main(["fit", str(results), "--response", "force_N,time_s", "--fit-summary", "-q", "--json",
                     str(reports / "fit.json")]) == 0
    if optimise:
        assert rsm_main(["optimise", str(reports / "fit.json"), "--goal", "force_N=min", "--goal", "time_s=min",
                         "-q", "--json", str(reports / "optimise.json")]) == 0
    return root


@pytest.fixture(scope="module")
def own_dir(tmp_path_factory) -> Path:
    return make_own_study(tmp_path_factory.mktemp("own"))


@pytest.fixture(scope="module")
def own_report(own_dir):
    return build_report(load_study(own_dir), figures=False)


def test_a_study_over_other_factors_is_reported_on_its_own(own_report):
    assert own_report.paper is False
    assert own_report.title == OWN_TITLE
    md = render_markdown(own_report)
    for paper_word in ("Table 6", "Table 7", "Table 8", "Table 10", "Eq. (12)", "Fig. 29"):
        assert paper_word not in md, paper_word
    assert "its factors are not the paper's" in md


def test_an_own_study_has_its_sections_and_not_the_demo_studies(own_report):
    assert [s.key for s in own_report.sections] == ["summary", "design", "anova", "equations", "diagnostics",
                                                    "surfaces", "optimisation", "diagnosis", "provenance"]
    titles = {s.key: s.title for s in own_report.sections}
    assert titles["anova"] == "ANOVA and fit statistics" and titles["design"] == "Design and responses"


def test_an_own_study_is_not_asked_for_the_papers_pieces(own_report):
    assert {m.piece for m in own_report.missing} == {"run", "diagnose"}
    hints = {m.piece: m.hint for m in own_report.missing}
    assert "bao2024" not in hints["run"] + hints["diagnose"]


def test_the_runs_table_lists_every_run_with_its_responses(own_dir, own_report):
    table = next(t for t in own_report.section("design").tables if t.key == "runs")
    frame = pd.read_csv(own_dir / "results" / "stalk.csv")
    assert table.n_rows == len(frame)
    assert "run_key" not in table.columns and "stalk_length_mm" in table.columns
    col = table.columns.index("force_N")
    assert [float(r[col].text) for r in table.rows] == pytest.approx(frame["force_N"], rel=5e-4)


def test_the_anova_is_the_fits_own_without_a_paper_column(own_dir, own_report):
    fit = FitResult.from_dict(json.loads((own_dir / "reports" / "fit.json").read_text()))
    anova = next(t for t in own_report.section("anova").tables if t.key == "anova-force_N")
    assert anova.columns[:6] == ("source", "df", "sum of squares", "mean square", "F", "p")
    rows = {r[0].text: r for r in anova.rows}
    ours = {row.source: row for row in fit.responses["force_N"].anova}
    assert set(rows) == set(ours)
    for source in ("Model", "angle_deg", "stalk_length_mm^2", "Residual"):
        assert float(rows[source][2].text) == pytest.approx(ours[source].sum_sq, rel=5e-4)


def test_the_coefficients_and_equations_are_the_fits(own_dir, own_report):
    fit = FitResult.from_dict(json.loads((own_dir / "reports" / "fit.json").read_text()))
    section = own_report.section("equations")
    coef = next(t for t in section.tables if t.key == "coef-force_N")
    est = {r[0].text: float(r[1].text) for r in coef.rows}
    for c in fit.responses["force_N"].actual:
        assert est[fit.responses["force_N"].label(c.term)] == pytest.approx(c.estimate, rel=5e-4)
    equations = [b for b in section.blocks if b.kind == "equation"]
    assert len(equations) == 4   # two responses, coded and actual


def test_the_optimum_is_shown_without_table_10(own_report):
    keys = [t.key for t in own_report.section("optimisation").tables]
    assert keys == ["solutions-our runs"]


def test_a_two_factor_surface_is_not_said_to_hold_a_third_factor(own_dir):
    report = build_report(load_study(own_dir), figures=True)
    captions = [f.caption for f in report.section("surfaces").figures]
    assert len(captions) == 2 and not any("third factor" in c for c in captions)


def test_the_papers_own_study_is_still_set_beside_the_paper(tmp_path):
    study = load_study(make_study(tmp_path / "paper"))
    assert compares_paper(study) is True
    report = build_report(study, figures=False)
    assert report.paper is True
    assert "Table 6" in report.section("design").title


def test_paper_none_reports_the_papers_factors_on_their_own(tmp_path):
    report = build_report(load_study(make_study(tmp_path / "paper")), figures=False, paper="none")
    assert report.paper is False and "Table 7" not in render_markdown(report).split("## 8.")[0]
    assert "`--paper none` was asked" in render_markdown(report)


def test_paper_bao2024_sets_an_own_study_beside_the_paper_without_a_failed_part(own_dir):
    report = build_report(load_study(own_dir), figures=False, paper="bao2024")
    assert report.paper is True
    assert "Table 6" in report.section("design").title
    assert not [w for w in report.warnings if "Table 10 point" in w]   # a model over other factors: no value there


def test_cli_records_the_choice_in_its_json_and_refuses_an_unknown_one(own_dir, tmp_path, capsys):
    out = tmp_path / "index.html"
    assert rsm_main(["report", "--study", str(own_dir), "-o", str(out), "--no-figures", "--json",
                     str(tmp_path / "r.json")]) == 0
    summary = json.loads((tmp_path / "r.json").read_text())
    assert summary["paper"] == "none" and "validation" not in summary["sections"]
    capsys.readouterr()
    with pytest.raises(SystemExit) as err:
        rsm_main(["report", "--study", str(own_dir), "-o", str(out), "--paper", "bao2025"])
    assert err.value.code == 2
    assert re.search(r"--paper: invalid choice: 'bao2025'", capsys.readouterr().err)


def test_the_fit_summary_is_shown_before_the_anova_with_its_suggestion(own_report):
    section = own_report.section("anova")
    keys = [t.key for t in section.tables]
    assert keys.index("fit-summary-sequential-force_N-our runs") < keys.index("anova-force_N")
    said = [b.text for b in section.blocks if b.kind == "paragraph" and b.text.startswith("Fit summary of")]
    assert len(said) == 2 and all("suggested" in t for t in said)


def test_a_confirmation_of_the_fit_gets_its_section_with_the_verdict(own_dir, tmp_path):
    study = tmp_path / "own"
    shutil.copytree(own_dir, study)
    fit = study / "reports" / "fit.json"
    assert rsm_main(["confirm", str(fit), "--at", "angle_deg=60,stalk_length_mm=25", "--observed", "force_N=99",
                     "--observed", "time_s=0.5", "--n", "2", "--json", str(study / "reports" / "confirm.json")]) == 0
    report = build_report(load_study(study), figures=False)
    section = report.section("confirmation")
    assert section is not None and section.title == "Confirmation runs"
    table = section.tables[0]
    verdict = {r[2].text: r[-1].text for r in table.rows}
    assert verdict["abscission force (N)"] == "no"   # 99 N is far outside a model of 3-14 N forces
    assert "comparisons confirmed" in section.blocks[1].text


def test_at_a_glance_names_a_response_whose_fit_summary_suggests_another_order(own_report):
    # time_s is a plane in angle and stalk length (plus noise): its fit summary suggests the linear model
    said = [b.text for b in own_report.section("summary").blocks if b.kind == "paragraph"]
    line = next(t for t in said if t.startswith("Fit summary (our runs): suggests"))
    assert "the Linear model for fracture time (s) (fitted: quadratic)" in line


def test_the_propagation_of_error_of_an_optimisation_is_in_the_report(own_dir, tmp_path):
    study = tmp_path / "own"
    shutil.copytree(own_dir, study)
    assert rsm_main(["optimise", str(study / "reports" / "fit.json"), "--goal", "force_N=min", "--goal",
                     "time_s=min", "--factor-sd", "angle_deg=3", "-q", "--no-plot", "--force", "--json",
                     str(study / "reports" / "optimise.json")]) == 0
    report = build_report(load_study(study), figures=False)
    table = next(t for t in report.section("optimisation").tables if t.key == "poe-our runs")
    assert "angle (°) 3" in table.title and table.n_rows >= 2


def test_a_study_of_three_or_more_factors_gets_a_perturbation_plot_two_factors_none(own_dir, tmp_path):
    two = build_report(load_study(own_dir), figures=True)
    assert not [f for f in two.section("surfaces").figures if f.key.startswith("perturb-")]
    study = make_study(tmp_path / "paper")      # the paper's three factors
    three = build_report(load_study(study), figures=True)
    keys = [f.key for f in three.section("surfaces").figures if f.key.startswith("perturb-")]
    assert "perturb-our runs-force_N" in keys and "perturb-refit of Table 6-time_s" in keys
