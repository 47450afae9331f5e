"""rsm fit --fit-summary: Design-Expert's Fit Summary compares the linear, 2FI, quadratic and cubic
models (sequential sums of squares, lack of fit, R² statistics) and suggests the highest order
that is significant and not aliased."""
import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from rsm.cli import main
from rsm.designs import make_design
from rsm.factors import Factor
from rsm.fit import FitResult, fit_models
from rsm.fit.summary import fit_summary
from rsm.terms import model_matrix, model_terms

CHEMREACT = Path(__file__).resolve().parents[1] / "rsm" / "data" / "chemreact" / "chemreact.csv"
CR_FACTORS = [Factor("Time", 80, 90), Factor("Temp", 170, 180)]
THREE = [Factor("a", 0, 1), Factor("b", 0, 1), Factor("c", 0, 1)]


def chemreact_summary():
    d = pd.read_csv(CHEMREACT)
    return fit_summary(d[["Time", "Temp"]].to_numpy(float), d["Yield"].to_numpy(float), CR_FACTORS, "Yield",
                       blocks=d["Block"].to_numpy())


def rows(summary, table="sequential"):
    return {r["source"]: r for r in summary.to_frame(table).to_dict("records")}


def test_sequential_sums_of_squares_are_r_rsm_published_anova_on_chemreact():
    # rsm 2.10.6 vignette, anova(rsm(Yield ~ Block + SO(x1, x2))): Block 69.531, FO 9.626, TWI 0.063,
    # PQ 17.791 (F 334.0539, p 1.135e-07), Residuals 0.186 on 7, lack of fit 0.053 on 3 (F 0.5307,
    # p 0.6851), pure error 0.133 on 4 (rsm/data/chemreact/rsm_published_output.txt).
    seq = rows(chemreact_summary())
    for source, ss, df in (("Block vs Mean", 69.531, 1), ("Linear vs Block", 9.626, 2), ("2FI vs Linear", 0.063, 1),
                           ("Quadratic vs 2FI", 17.791, 2), ("Residual", 0.186, 7)):
        # printed to 3 decimals (0.0625 as 0.063): within half a unit of the last digit, the boundary included
        assert seq[source]["sum_sq"] == pytest.approx(ss, abs=5.0001e-4) and seq[source]["df"] == df
    # the last order's F is against its own residual, as R's is against the full model's
    assert seq["Quadratic vs 2FI"]["F"] == pytest.approx(334.0539, rel=1e-6)
    assert seq["Quadratic vs 2FI"]["p"] == pytest.approx(1.135e-07, rel=1e-3)
    lof = rows(chemreact_summary(), "lack_of_fit")
    assert lof["Quadratic"]["sum_sq"] == pytest.approx(0.053, abs=5e-4) and lof["Quadratic"]["df"] == 3
    assert lof["Quadratic"]["F"] == pytest.approx(0.5307, abs=5e-5) and lof["Quadratic"]["p"] == pytest.approx(0.6851, abs=5e-5)
    assert lof["Pure Error"]["sum_sq"] == pytest.approx(0.1333, abs=5e-5) and lof["Pure Error"]["df"] == 4


def test_the_sequential_rows_add_up_to_the_total():
    s = chemreact_summary()
    seq = rows(s)
    parts = ["Mean vs Total", "Block vs Mean", "Linear vs Block", "2FI vs Linear", "Quadratic vs 2FI", "Residual"]
    assert sum(seq[p]["sum_sq"] for p in parts) == pytest.approx(seq["Total"]["sum_sq"], rel=1e-12)
    assert sum(seq[p]["df"] for p in parts) == seq["Total"]["df"] == 14


def test_each_orders_statistics_are_those_of_its_own_fit():
    d = pd.read_csv(CHEMREACT)
    s = chemreact_summary()
    for order in ("linear", "2fi", "quadratic"):
        fit = fit_models(d, CR_FACTORS, ["Yield"], order, block_column="Block").responses["Yield"].fit
        stat = next(o for o in s.orders if o.order == order)
        for name in ("std_dev", "r2", "adj_r2", "pred_r2", "press"):
            assert getattr(stat, name) == pytest.approx(getattr(fit, name), rel=1e-9), (order, name)


def test_the_cubic_is_aliased_on_a_central_composite_design():
    s = chemreact_summary()
    cubic = next(o for o in s.orders if o.order == "cubic")
    assert cubic.aliased and cubic.r2 is None
    cubic_row = next(r for r in s.sequential if r.source == "Cubic vs Quadratic")
    assert cubic_row.aliased and cubic_row.F is None and cubic_row.p is None


def _ccd_data(beta_quadratic: float, seed: int):
    """A 3-factor CCD (6 centre runs) with a known second-order truth plus unit noise."""
    design = make_design("ccd", THREE, center=6).table
    x = design[["a", "b", "c"]].to_numpy(float)
    coded = np.column_stack([f.code(x[:, j]) for j, f in enumerate(THREE)])
    beta = np.array([10, 4, -3, 2, 1.5, 0, 0, beta_quadratic, -beta_quadratic, 0], float)
    y = model_matrix(coded, model_terms(3, "quadratic")) @ beta + np.random.default_rng(seed).normal(0, 1, len(x))
    return x, y


def test_a_strong_curvature_gets_the_quadratic_suggested_and_a_plane_the_linear():
    x, y = _ccd_data(6.0, 0)
    assert fit_summary(x, y, THREE).suggested == "quadratic"
    x, y = _ccd_data(0.0, 1)
    plane = x @ np.array([8.0, -6.0, 4.0]) + np.random.default_rng(2).normal(0, 1, len(x))
    assert fit_summary(x, plane, THREE).suggested == "linear"


def test_pure_noise_suggests_no_model():
    x, _ = _ccd_data(0.0, 0)
    noise = np.random.default_rng(4).normal(0, 1, len(x))
    s = fit_summary(x, noise, THREE)
    assert s.suggested == "mean" and "No order's added terms are significant" in s.reason


def test_the_summary_travels_through_the_fit_json(tmp_path):
    data = tmp_path / "cr.csv"
    data.write_text(CHEMREACT.read_text())
    assert main(["fit", str(data), "--factors", "Time,Temp", "--response", "Yield", "--block", "Block", "--range",
                 "Time=80:90", "--range", "Temp=170:180", "--fit-summary", "-q", "--json", str(tmp_path / "f.json"),
                 "--report-dir", str(tmp_path / "rep")]) == 0
    back = FitResult.from_dict(json.loads((tmp_path / "f.json").read_text())).summaries["Yield"]
    assert back == chemreact_summary()
    assert (tmp_path / "rep" / "fit_Yield_fit_summary_sequential.csv").exists()
    md = (tmp_path / "rep" / "fit.md").read_text()
    assert "### Fit summary: which order the data support" in md and "Suggested: **Quadratic** (`--model quadratic`). Quadratic: the highest order" in md


def test_a_fit_of_another_order_than_the_suggested_one_gets_a_note(tmp_path, capsys):
    data = tmp_path / "cr.csv"
    data.write_text(CHEMREACT.read_text())
    assert main(["fit", str(data), "--factors", "Time,Temp", "--response", "Yield", "--block", "Block",
                 "--model", "linear", "--fit-summary", "-q"]) == 0
    err = capsys.readouterr().err
    assert re.search(r"rsm fit: note: Yield: the fit summary suggests --model quadratic, not the linear fitted", err)


def test_without_replicates_the_lack_of_fit_is_said_to_be_untestable(tmp_path):
    from rsm.reference import reference_path
    assert main(["fit", str(reference_path("table6_runs.csv")), "--factors", "angle_deg,pull_mm_s,twist_rad_s",
                 "--response", "force_N", "--fit-summary", "-q", "--report-dir", str(tmp_path)]) == 0
    md = (tmp_path / "fit.md").read_text()
    assert "Lack of fit: no test, since no point is replicated" in md


def test_an_order_that_adds_nothing_the_design_can_estimate_has_no_sum_of_squares():
    # a 2^2 factorial with one centre run: the cubic adds no rank to the (already aliased) quadratic
    two = THREE[:2]
    x = make_design("full-factorial", two, center=1).table[["a", "b"]].to_numpy(float)
    y = 3 + x @ np.array([2.0, -1.0]) + 0.5 * x[:, 0] * x[:, 1] + np.random.default_rng(0).normal(0, 0.01, len(x))
    s = fit_summary(x, y, two)
    cubic = next(r for r in s.sequential if r.source == "Cubic vs Quadratic")
    assert cubic.df == 0 and cubic.sum_sq == 0.0 and cubic.aliased
    assert [o.order for o in s.orders if o.aliased] == ["quadratic", "cubic"]


def test_model_suggested_fits_each_response_at_its_own_suggestion_and_optimise_reads_it(tmp_path):
    from rsm.reference import reference_path
    fit = tmp_path / "f.json"
    assert main(["fit", str(reference_path("table6_runs.csv")), "--factors", "angle_deg,pull_mm_s,twist_rad_s",
                 "--response", "force_N,time_s", "--model", "suggested", "-q", "--json", str(fit)]) == 0
    back = FitResult.from_dict(json.loads(fit.read_text()))
    assert back.model_order == "force_N=quadratic,time_s=2fi"   # Table 6's time: quadratic vs 2FI p = 0.12
    assert (back.order_of("force_N"), back.order_of("time_s")) == ("quadratic", "2fi")
    assert len(back.models["force_N"].terms) == 9 and len(back.models["time_s"].terms) == 6
    assert main(["optimise", str(fit), "--goal", "force_N=min:5:15", "--goal", "time_s=min:0.7:1.3", "-q"]) == 0


def test_model_per_response_fits_the_orders_named_and_the_quadratic_elsewhere(tmp_path):
    d = pd.read_csv(CHEMREACT).assign(Other=lambda f: f["Yield"] * 2)
    fit = fit_models(d, CR_FACTORS, ["Yield", "Other"], {"Yield": "linear"})
    assert (fit.order_of("Yield"), fit.order_of("Other")) == ("linear", "quadratic")
    assert len(fit.models["Yield"].terms) == 2 and len(fit.models["Other"].terms) == 5


@pytest.mark.parametrize("model, message", [
    ("stalk_N=linear", "--model stalk_N=...: stalk_N is not a --response (Yield)"),
])
def test_a_per_response_model_naming_another_response_is_one_line(tmp_path, capsys, model, message):
    assert main(["fit", str(CHEMREACT), "--factors", "Time,Temp", "--response", "Yield", "--model", model, "-q"]) == 2
    assert capsys.readouterr().err.splitlines() == [f"rsm fit: error: {message}"]


def test_model_suggested_refuses_a_response_the_data_give_no_order_for(tmp_path, capsys):
    x, _ = _ccd_data(0.0, 0)
    noise = np.random.default_rng(4).normal(0, 1, len(x))
    data = tmp_path / "noise.csv"
    pd.DataFrame({"a": x[:, 0], "b": x[:, 1], "c": x[:, 2], "y": noise}).to_csv(data, index=False)
    assert main(["fit", str(data), "--factors", "a,b,c", "--response", "y", "--model", "suggested", "-q"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("rsm fit: error: y: the fit summary suggests no factor terms")
    assert err[0].endswith("give its order, e.g. --model y=linear")
