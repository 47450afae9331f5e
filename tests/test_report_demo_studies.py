"""The report's sections of the calibrated study and the retention study: Table 6 beside both
solvers, the optima beside Table 10 and the lab's 60° test, and retention beside Table 11's field
rates with binomial intervals; each says what is missing when its files are absent."""
from __future__ import annotations

import math

import numpy as np
import pytest

from demo_extras import add_demo_studies
from rsm.report import build_report, load_study
from test_report import make_study


def _section(report, key):
    return next(s for s in report.sections if s.key == key)


def _table(section, key):
    return next(t for t in section.tables if t.key == key)


def _text(section) -> str:
    return " ".join(b.text for b in section.blocks if getattr(b, "kind", "") == "paragraph")


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    root = add_demo_studies(make_study(tmp_path_factory.mktemp("demo_studies")))
    return build_report(load_study(root), figures=False)


def test_table_6_stands_beside_the_uncalibrated_and_the_calibrated_runs(report):
    t = _table(_section(report, "calibrated_runs"), "calibrated-runs")
    assert t.n_rows == 36
    assert list(t.columns[4:9]) == ["Table 6", "uncal.", "Δ", "cal.", "Δ"]
    row = t.rows[0]                    # run 1: 0°, made-up calibrated force = 0.5 x the uncalibrated
    assert float(row[8].text.rstrip("%")) == pytest.approx(100 * (0.5 * float(row[5].text) - 25.05) / 25.05, abs=0.2)
    assert any("uncalibrated" in n and "calibrated." in n for n in t.notes)


def test_the_optima_stand_beside_table_10_and_the_labs_60_degree_test(report):
    t = _table(_section(report, "calibrated_optima"), "calibrated-optima")
    labels = [r[0].text for r in t.rows]
    assert labels[:2] == ["Table 10 (the paper's optimum)", "lab, chuck at 60° (Section 3.2, mean of 3)"]
    assert [c.text for c in t.rows[1][1:6]] == ["60", "3", "2.115", "8.92", "1.04"]
    assert "calibrated solver (twist 0–3.14)" in labels and "calibrated solver (twist 0–1.57, as printed)" in labels
    printed = t.rows[labels.index("calibrated solver (twist 0–1.57, as printed)")]
    assert float(printed[3].text) <= 1.57 + 1e-6
    words = _text(_section(report, "calibrated_optima"))
    assert "Why they differ" in words and "8.92 measured (-48%)" in words


def test_each_posture_is_compared_with_table_11_within_its_binomial_interval(report):
    sec = _section(report, "retention")
    t = _table(sec, "retention-table11")
    rows = {r[0].text: r for r in t.rows}
    t10 = rows["Table 10's posture"]
    assert t10[4].text == "188 / 200" and t10[5].text == "94.0%"
    assert t10[8].text == "optimal: 78 / 83" and t10[10].text == "86.7% … 97.4%"   # Wilson of 78/83
    assert t10[11].text == "inside"
    assert rows["our calibrated force/time optimum"][11].text == "outside the field's interval"   # 200/200
    p2p = next(r for k, r in rows.items() if k.startswith("point-to-point"))
    assert p2p[4].text == f"{34 + 30 + 25 + 22 + 27 + 31} / 204" and p2p[8].text == "point-to-point: 56 / 74"
    assert "differs from Table 11 by more than the field trial's own binomial interval" in _text(sec)


def test_the_retention_fit_gives_its_anova_and_the_optimum_with_its_interval(report):
    sec = _section(report, "retention")
    anova = _table(sec, "retention-anova")
    assert [r[0].text for r in anova.rows][:2] == ["Model", "angle_deg"]
    opt = _table(sec, "retention-optimum")
    assert opt.rows[0][0].text == "optimum" and "…" in opt.rows[0][5].text
    lo, hi = (float(x.strip().rstrip("%")) for x in opt.rows[0][5].text.split("…"))
    assert lo <= float(opt.rows[0][4].text.rstrip("%")) <= hi


def test_the_strength_spread_the_field_rates_would_need_reproduces_them():
    """needed_spread's CV, drawn as independent lognormal strengths, loses the field's share of
    stalks in a pull along the stalk (the stalk's failure stress below the layer's strength)."""
    from rsm.report.sections.retention import needed_spread

    class Run:
        data = {"population": {"params": {"stalk_failure_stress_MPa": {"dist": "lognormal", "mean": 5.56, "sd": 0.378},
                                          "layer_normal_strength_MPa": {"dist": "lognormal", "mean": 4.283,
                                                                        "sd": 0.291}}}}

    text = needed_spread(Run())
    assert "0.3% of apples" in text
    cv = float(text.split("(point-to-point) would need a CV of ")[1].split("%")[0]) / 100
    rng = np.random.default_rng(0)
    s = math.sqrt(math.log1p(cv * cv))
    stalk = 5.56 * np.exp(rng.normal(-s * s / 2, s, 400_000))
    layer = 4.283 * np.exp(rng.normal(-s * s / 2, s, 400_000))
    assert np.mean(stalk < layer) == pytest.approx(1 - 56 / 74, abs=0.005)


def test_constant_retention_has_no_model_and_says_so(tmp_path):
    root = add_demo_studies(make_study(tmp_path / "study"), constant_retention=True)
    sec = _section(build_report(load_study(root), figures=False), "retention")
    assert "a constant response has no model" in _text(sec)
    assert "retention-anova" not in [t.key for t in sec.tables]


def test_without_their_files_the_sections_say_what_is_missing_and_show_no_table(tmp_path):
    rep = build_report(load_study(make_study(tmp_path / "study")), figures=False)
    for key in ("calibrated_runs", "calibrated_optima", "retention"):
        sec = _section(rep, key)
        assert not sec.tables, key
        assert any(b.cls == "missing" and "scripts/demo.sh" in b.text for b in sec.blocks), key


def test_a_malformed_retention_file_loses_its_tables_not_the_report(tmp_path):
    root = add_demo_studies(make_study(tmp_path / "study"))
    (root / "results" / "retention.csv").write_text("run,angle_deg\n1,45\n")
    rep = build_report(load_study(root), figures=False)
    sec = _section(rep, "retention")
    assert "retention-points" not in [t.key for t in sec.tables]
    assert any("retention" in w for w in rep.warnings)


def test_the_calibration_paragraph_names_the_effects_added_as_the_loops_json_records_them():
    from types import SimpleNamespace

    from rsm.report.sections.calibrated_runs import calibration_paragraphs
    doc = {"data": "m.csv", "fidelity": "coarse", "candidates": ["grip_slip", "layer_area"],
           "effects_added": [{"effect": "grip_slip", "parameters": {"grip_slip_torque_Nmm": 97.0},
                              "drop_by_line": [{"line": 15, "drop": 571.3}]}],
           "parameters": {"grip_slip_torque_Nmm": 97.0}, "solves": {"solved": 0}}
    text = calibration_paragraphs(SimpleNamespace(data=doc))[0].text
    assert "with the candidate effects grip_slip, layer_area: added grip_slip (grip_slip_torque_Nmm = 97" in text
    assert "drop_by_line" not in text and "{" not in text
