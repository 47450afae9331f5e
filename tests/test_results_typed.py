"""Every result type reads back what it writes (``from_dict(to_dict())``) and gives its tables as
DataFrames (``to_frame``), as statsmodels' results do (issue 16, "typed results")."""
from __future__ import annotations

import json

import pandas as pd
import pytest

from demo_tables import build_demo_study
from rsm.diagnose.report import DiagnoseDocument
from rsm.factors import Factor
from rsm.fit import FitResult, fit_models
from rsm.optimise.record import OptimisationRecord
from rsm.reference import reference_dir


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    root = tmp_path_factory.mktemp("demo")
    build_demo_study(root)
    return root / "reports"


@pytest.mark.parametrize("name", ["fit.json", "paper_fit.json"])
def test_a_fit_file_reads_back_to_the_same_json(reports, name):
    doc = json.loads((reports / name).read_text())
    fit = FitResult.from_dict(doc)
    assert fit.to_dict() == doc
    assert set(fit.responses) == {"force_N", "time_s"}


def test_a_blocked_fit_with_a_path_reads_back_to_the_same_json():
    data = pd.read_csv(reference_dir("chemreact") / "chemreact.csv")
    factors = [Factor("Time", 80, 90), Factor("Temp", 170, 180)]
    fit = fit_models(data, factors, ["Yield"], block_column="Block")
    fit.add_path("ascent", steps=3)
    doc = json.loads(json.dumps(fit.to_dict()))
    back = FitResult.from_dict(doc)
    assert back.to_dict() == doc
    assert back.responses["Yield"].blocks.levels == fit.responses["Yield"].blocks.levels
    assert back.responses["Yield"].canonical.nature == fit.responses["Yield"].canonical.nature == "maximum"


def test_every_table_of_a_fit_is_a_dataframe(reports):
    fit = FitResult.from_dict(json.loads((reports / "paper_fit.json").read_text()))
    r = fit.responses["force_N"]
    anova = r.to_frame("anova")
    assert list(anova["source"][:2]) == ["Model", "angle_deg"] and anova.loc[0, "df"] == 9
    for table in ("fit", "coefficients_coded", "coefficients_actual", "diagnostics", "canonical"):
        assert isinstance(r.to_frame(table), pd.DataFrame) and len(r.to_frame(table)) > 0
    assert len(r.to_frame("diagnostics")) == 36
    stats = fit.to_frame()
    assert list(stats.columns) == ["force_N", "time_s"] and stats.loc["r2", "force_N"] == pytest.approx(0.9, abs=1e-4)
    with pytest.raises(ValueError, match="no blocks"):
        r.to_frame("blocks")


def test_a_diagnosis_file_reads_back_to_the_same_json(reports):
    doc = json.loads((reports / "diagnose.json").read_text())
    diag = DiagnoseDocument.from_dict(doc)
    assert diag.to_dict() == doc
    force = diag.diagnosis("force_N")
    assert [e.label for e in force.effects] == list(force.to_frame("effects")["label"])
    errors = force.to_frame("errors").set_index("model")
    assert errors.loc["final", "cv_rmse"] < errors.loc["base", "cv_rmse"]
    assert set(diag.optimum.to_frame()["models"]) >= {"optimum, base models", "optimum, corrected models"}


@pytest.mark.parametrize("name", ["optimise.json", "paper_optimise.json"])
def test_an_optimisation_file_reads_back_with_typed_solutions(reports, name):
    doc = json.loads((reports / name).read_text())
    rec = OptimisationRecord.from_dict(doc)
    assert rec.to_dict() == doc
    frame = rec.to_frame()
    assert len(frame) == len(doc["solutions"])
    assert frame.loc[0, "D"] == doc["solutions"][0]["desirability"]["overall"]
    assert rec.at[0].solution.factors["twist_rad_s"] == pytest.approx(2.115)
    assert [g.name for g in rec.goals][:2] == ["force_N", "time_s"]


def test_a_calibration_reads_back_to_the_same_json_and_gives_its_tables():
    from rsm.calibrate.result import CalibrationResult
    from test_calibrate_loop import run as calibrate_on_the_double

    result = calibrate_on_the_double({"dip_depth": 0.3}, seed=1)
    doc = json.loads(json.dumps(result.to_json()))
    back = CalibrationResult.from_dict({**doc, "command": ["rsm", "calibrate"], "rsm_version": "x"})
    assert back.to_json() == doc
    residuals = back.to_frame("residuals")
    assert len(residuals) == len(doc["residuals"]) and {"measured", "before", "after"} <= set(residuals.columns)
    errors = back.to_frame("errors")
    assert set(errors["when"]) == {"before", "after"}
