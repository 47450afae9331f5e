"""rsm diagnose on the command line: output contract, modes and bad input."""
import json

import numpy as np
import pandas as pd
import pytest
from pydoe import ccdesign

from rsm.cli import main
from rsm.fit.model import FittedModel
from rsm.factors import Factor
from rsm.reference import reference_path
from rsm.terms import model_matrix, model_terms

FACTORS = "x1,x2,x3"


def _write(tmp_path, df, name="data.csv"):
    path = tmp_path / name
    df.to_csv(path, index=False)
    return path


def _planted(seed=0, n_rep=1):
    x = np.vstack([ccdesign(3)] * n_rep)
    n = len(x)
    rng = np.random.default_rng(seed)
    df = pd.DataFrame(x, columns=["x1", "x2", "x3"])
    df["run"] = rng.permutation(n) + 1
    df["aux"] = rng.normal(size=n)
    df["y"] = 30 + 2 * x[:, 0] + x[:, 1] * x[:, 2] + 2.5 * df["aux"] + rng.normal(0, 0.5, n)
    return df


def _ranges():
    return ["--range", "x1=-1:1", "--range", "x2=-1:1", "--range", "x3=-1:1"]


def test_json_has_exactly_the_fields_the_issue_lists(tmp_path):
    data = _write(tmp_path, _planted())
    out = tmp_path / "d.json"
    rc = main(["diagnose", str(data), "--factors", FACTORS, "--response", "y", "--order-column", "run",
               *_ranges(), "--json", str(out)])
    assert rc == 0
    doc = json.loads(out.read_text())
    for key in ("tests", "effects", "ambiguous", "error_before", "error_after", "command", "rsm_version"):
        assert key in doc
    assert doc["command"][:3] == ["rsm", "diagnose", str(data)]
    assert {"name", "statistic", "p", "p_adjusted"} <= set(doc["tests"][0])
    eff = doc["effects"][0]
    assert eff["kind"] == "covariate" and eff["column"] == "aux" and eff["label"] == "aux"
    assert {"p_adjusted", "selection_frequency", "estimate", "ci_low", "ci_high"} <= set(eff)
    for which in ("error_before", "error_after"):
        assert set(doc[which]) == {"rmse", "cv_rmse", "press"}
    assert doc["error_after"]["cv_rmse"] < doc["error_before"]["cv_rmse"]


def test_term_effects_carry_their_powers_as_a_mapping(tmp_path):
    x = ccdesign(3)
    rng = np.random.default_rng(4)
    df = pd.DataFrame(x, columns=["x1", "x2", "x3"])
    df["y"] = 30 + x[:, 0] + 4 * x[:, 0] * x[:, 1] * x[:, 2] + rng.normal(0, 0.3, len(x))
    out = tmp_path / "d.json"
    assert main(["diagnose", str(_write(tmp_path, df)), "--factors", FACTORS, "--response", "y", *_ranges(),
                 "--json", str(out)]) == 0
    eff = json.loads(out.read_text())["effects"][0]
    assert eff["kind"] == "term" and eff["term"] == {"x1": 1, "x2": 1, "x3": 1}


def test_report_dir_gets_markdown_and_residual_plots(tmp_path):
    data = _write(tmp_path, _planted())
    rep = tmp_path / "rep"
    assert main(["diagnose", str(data), "--factors", FACTORS, "--response", "y", "--order-column", "run",
                 *_ranges(), "--report-dir", str(rep)]) == 0
    md = (rep / "diagnose.md").read_text()
    assert "Error before and after" in md and "covariate aux" in md
    png = rep / "diagnose_y_residuals.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_model_mode_explains_the_discrepancy_of_an_external_model(tmp_path):
    # The external model lacks the x1*x2 interaction the data have.
    x = np.vstack([ccdesign(3)] * 2)
    rng = np.random.default_rng(7)
    factors = [Factor("x1", -1, 1), Factor("x2", -1, 1), Factor("x3", -1, 1)]
    terms = model_terms(3, "quadratic")
    coef = np.zeros(len(terms) + 1)
    coef[0], coef[1] = 20.0, 1.5
    truth = model_matrix(x, terms) @ coef + 2.0 * x[:, 0] * x[:, 1]
    df = pd.DataFrame(x, columns=["x1", "x2", "x3"])
    df["y"] = truth + rng.normal(0, 0.3, len(x))
    fm = FittedModel("y", tuple(factors), tuple(terms), coef, np.eye(len(coef)) * 0.01, 0.3, 30)
    fit = tmp_path / "fit.json"
    fit.write_text(json.dumps({"factors": [f.to_dict() for f in factors], "responses": {"y": {"model": fm.to_dict()}}}))
    out = tmp_path / "d.json"
    assert main(["diagnose", str(_write(tmp_path, df)), "--factors", FACTORS, "--response", "y",
                 "--model", str(fit), "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["mode"] == "model"
    assert doc["effects"][0]["term"] == {"x1": 1, "x2": 1}
    assert doc["error_after"]["rmse"] < 0.5 * doc["error_before"]["rmse"]


def test_both_responses_of_table6_in_refit_mode(tmp_path):
    out = tmp_path / "d.json"
    rc = main(["diagnose", str(reference_path("table6_runs.csv")), "--factors", "angle_deg,pull_mm_s,twist_rad_s",
               "--range", "twist_rad_s=0:3.14", "--response", "force_N", "--response", "time_s",
               "--order-column", "order", "--json", str(out)])
    assert rc == 0
    doc = json.loads(out.read_text())
    assert set(doc["responses"]) == {"force_N", "time_s"}
    force = doc["responses"]["force_N"]
    # the other response is never a covariate candidate
    assert not any(c.get("column") == "time_s" for c in force["candidates"])
    # PRESS of the refitted quadratic on every run is the one the README says the data give; runs 26
    # and 35 reject the outlier test (in the detection family) and the search runs without them
    assert force["error_before_all_runs"]["press"] == pytest.approx(320.2, abs=0.1)
    assert sorted(o["run"] for o in force["outliers"]) == [26, 35]
    assert force["n_runs_used"] == 34 and force["error_before"]["press"] < 320.2


def _err(capsys):
    err = capsys.readouterr().err.strip()
    assert err.startswith("rsm diagnose: error:") and "\n" not in err and "Traceback" not in err
    return err


def test_nan_in_the_response_is_a_one_line_error(tmp_path, capsys):
    df = _planted()
    df.loc[3, "y"] = np.nan
    rc = main(["diagnose", str(_write(tmp_path, df)), "--factors", FACTORS, "--response", "y", *_ranges()])
    assert rc == 2
    assert "y" in _err(capsys)


def test_too_few_runs_is_a_one_line_error(tmp_path, capsys):
    df = _planted().iloc[:11]
    rc = main(["diagnose", str(_write(tmp_path, df)), "--factors", FACTORS, "--response", "y", *_ranges()])
    assert rc == 2
    assert "too few" in _err(capsys)


def test_a_non_numeric_order_column_is_a_one_line_error(tmp_path, capsys):
    df = _planted()
    df["run"] = df["run"].astype(str)
    df.loc[2, "run"] = "third"
    rc = main(["diagnose", str(_write(tmp_path, df)), "--factors", FACTORS, "--response", "y",
               "--order-column", "run", *_ranges()])
    assert rc == 2
    assert "numeric" in _err(capsys)


def test_a_failed_run_leaves_no_json(tmp_path, capsys):
    df = _planted()
    df.loc[0, "y"] = np.nan
    out = tmp_path / "d.json"
    assert main(["diagnose", str(_write(tmp_path, df)), "--factors", FACTORS, "--response", "y", *_ranges(),
                 "--json", str(out)]) == 2
    assert not out.exists()
    _err(capsys)


def test_help_describes_the_command(capsys):
    with pytest.raises(SystemExit) as e:
        main(["diagnose", "--help"])
    assert e.value.code == 0
    assert "--order-column" in capsys.readouterr().out


# The calibrated solver's times on a 15-run Box-Behnken design (angle 30-75 deg, pull 2-8 mm/s, twist
# 1-3 rad/s; coarse): the diagnosis adds a log transform, whose cross-validated RMSE in seconds is
# above the base model's although on the normalised Box-Cox scale, where it was judged, it is below.
BBD_TIMES = [(75, 8, 2, 0.47849904), (52.5, 8, 1, 0.32416585), (75, 5, 1, 0.75996015), (52.5, 2, 1, 1.37397645),
             (30, 8, 2, 0.09840406), (52.5, 5, 2, 0.55706476), (30, 2, 2, 0.10831230), (75, 5, 3, 0.76251058),
             (30, 5, 1, 0.18698784), (52.5, 5, 2, 0.55706476), (52.5, 5, 2, 0.55706476), (75, 2, 2, 1.89471202),
             (30, 5, 3, 0.07174347), (52.5, 2, 3, 1.37870659), (52.5, 8, 3, 0.35100406)]


def test_a_transform_added_says_it_was_judged_on_the_box_cox_scale_not_in_the_responses_units(tmp_path, capsys):
    data = _write(tmp_path, pd.DataFrame(BBD_TIMES, columns=["angle_deg", "pull_mm_s", "twist_rad_s", "time_s"]))
    assert main(["diagnose", str(data), "--factors", "angle_deg,pull_mm_s,twist_rad_s", "--response", "time_s",
                 "--json", str(tmp_path / "d.json"), "--report-dir", str(tmp_path / "rep")]) == 0
    out = capsys.readouterr().out
    doc = json.loads((tmp_path / "d.json").read_text())
    assert [e["kind"] for e in doc["effects"]] == ["transform"]
    assert doc["error_after"]["cv_rmse"] > doc["error_before"]["cv_rmse"]   # in seconds: it rose
    assert "(the transform was kept for its lower cross-validated RMSE on the normalised Box-Cox scale" in out
    md = (tmp_path / "rep" / "diagnose.md").read_text()
    assert "The transform was kept for its lower cross-validated RMSE on the normalised Box-Cox scale" in md


def test_another_output_of_rsm_run_is_skipped_as_a_covariate_with_a_note(tmp_path):
    """A results table of rsm run: time_s is measured with force_N, so it is no candidate covariate for it,
    and the status columns are no blocks; --covariate still tests it."""
    df = _planted()
    df = df.rename(columns={"y": "force_N"}).drop(columns=["aux"])
    df["time_s"] = 0.1 * df["force_N"] + np.random.default_rng(1).normal(0, 0.01, len(df))
    for name, value in (("status", "ok"), ("reason", ""), ("run_key", [f"k{i}" for i in range(len(df))]),
                        ("outcome", ["detached", "no_separation"] * (len(df) // 2) + ["detached"] * (len(df) % 2))):
        df[name] = value
    data = _write(tmp_path, df)
    out = tmp_path / "d.json"
    assert main(["diagnose", str(data), "--factors", FACTORS, "--response", "force_N", *_ranges(),
                 "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    skipped = {s["label"]: s["reason"] for s in doc["skipped"] if s["kind"] in ("covariate", "block")}
    for name in ("time_s", "status", "run_key", "outcome"):
        assert skipped[name].startswith("is computed by the runs (an output, measured with the response)"), name
    assert not any("time_s" in t["name"] for t in doc["tests"])
    assert not any(e["label"] == "time_s" for e in doc["effects"])
    assert main(["diagnose", str(data), "--factors", FACTORS, "--response", "force_N", *_ranges(),
                 "--covariate", "time_s", "--json", str(out), "--force"]) == 0
    assert any(c["label"] == "time_s" for c in json.loads(out.read_text())["candidates"])


def test_the_columns_rsm_run_computed_are_told_by_the_tables_header():
    from rsm.runs.design import computed_columns

    outputs = ("force_N", "time_s")
    results = ["run", "angle_deg", "pull_mm_s", "twist_rad_s", "block", "force_N", "time_s",
               "status", "reason", "run_key", "outcome"]
    assert computed_columns(results, outputs) == ("force_N", "time_s", "status", "reason", "run_key", "outcome")
    apples = ["run", "angle_deg", "sample", "stalk_diameter_mm", "force_N", "time_s", "status", "reason", "run_key",
              "outcome"]
    assert "stalk_diameter_mm" not in computed_columns(apples, outputs)
    population = ["run", "angle_deg", "n_apples", "n_picked", "retention_rate", "time_s_mean"]
    assert computed_columns(population, outputs) == ("n_apples", "n_picked", "retention_rate", "time_s_mean")
    assert computed_columns(["x1", "x2", "force_N", "time_s", "day"], outputs) == ()


def test_a_design_of_fewer_runs_than_ten_is_cross_validated_leave_one_out_by_default(tmp_path):
    rng = np.random.default_rng(3)
    x = np.array([(a, b) for a in (-1, 0, 1) for b in (-1, 0, 1)], dtype=float)
    df = pd.DataFrame(x, columns=["x1", "x2"])
    df["y"] = 5 + x[:, 0] - 2 * x[:, 1] + rng.normal(0, 0.1, len(x))
    out = tmp_path / "d.json"
    rc = main(["diagnose", str(_write(tmp_path, df)), "--factors", "x1,x2", "--response", "y", "--base", "linear",
               "--range", "x1=-1:1", "--range", "x2=-1:1", "--json", str(out)])
    assert rc == 0
    assert json.loads(out.read_text())["cv"] == {"folds": 9, "repeats": 2}


def test_a_design_too_small_even_for_leave_one_out_says_to_add_runs_not_folds(tmp_path, capsys):
    rng = np.random.default_rng(4)
    x = np.array([(a, b) for a in (-1, 0, 1) for b in (-1, 0, 1)], dtype=float)
    df = pd.DataFrame(x, columns=["x1", "x2"])
    df["y"] = 5 + x[:, 0] - 2 * x[:, 1] + x[:, 0] ** 2 + rng.normal(0, 0.1, len(x))
    rc = main(["diagnose", str(_write(tmp_path, df)), "--factors", "x1,x2", "--response", "y",
               "--range", "x1=-1:1", "--range", "x2=-1:1"])
    assert rc == 2
    err = _err(capsys)
    assert "leave-one-out cross-validation of the 9 runs keeps 8 in each training fold" in err and "add runs" in err


def test_an_undefined_press_is_printed_as_undefined_not_nan(tmp_path, capsys):
    # a four-factor Box-Behnken with one centre run: only that run tells the squares from the
    # intercept, so its leverage is 1 and PRESS has no value
    from rsm.designs import make_design
    names = ["x1", "x2", "x3", "x4"]
    x = make_design("box-behnken", [Factor(n, -1, 1) for n in names], center=1).table[names].to_numpy(float)
    y = model_matrix(x, model_terms(4, "quadratic")) @ np.arange(1.0, 16.0)
    df = pd.DataFrame(x, columns=names).assign(y=y + np.random.default_rng(0).normal(0, 0.3, len(x)))
    assert main(["diagnose", str(_write(tmp_path, df)), "--factors", ",".join(names), "--response", "y",
                 "--seed", "0"]) == 0
    out = capsys.readouterr().out
    assert "PRESS undefined" in out and "nan" not in out
