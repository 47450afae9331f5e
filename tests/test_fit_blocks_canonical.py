"""rsm fit with blocks and canonical analysis (issue 18): ChemReact (Myers, Montgomery & Anderson-Cook
Table 7.6, the data R rsm ships) against an independent numpy least-squares computation and against
R rsm's published output; canonical analysis on known quadratics; the path of steepest ascent."""
import json
from importlib import resources

import numpy as np
import pandas as pd
import pytest

from rsm.factors import Factor
from rsm.fit import fit_models, load_models
from rsm.fit.canonical import canonical_analysis, steepest_path
from rsm.terms import model_terms

CR = resources.files("rsm") / "data" / "chemreact" / "chemreact.csv"
CR_FACTORS = [Factor("Time", 80, 90), Factor("Temp", 170, 180)]  # R rsm's coding: (Time-85)/5, (Temp-175)/5


@pytest.fixture(scope="module")
def chemreact_json(tmp_path_factory):
    from conftest import run_cli
    out = tmp_path_factory.mktemp("cr") / "fit.json"
    res = run_cli("fit", CR, "--factors", "Time,Temp", "--response", "Yield", "--block", "Block",
                  "--range", "Time=80:90", "--range", "Temp=170:180", "--json", out, "-q")
    assert res.returncode == 0, res.stderr
    return json.loads(out.read_text())


def numpy_reference():
    """The same model by plain numpy: columns 1, x1, x2, x1x2, x1^2, x2^2, block (+1 B1, -1 B2)."""
    df = pd.read_csv(CR)
    x1, x2 = (df["Time"].to_numpy() - 85) / 5, (df["Temp"].to_numpy() - 175) / 5
    blk = np.where(df["Block"] == "B1", 1.0, -1.0)
    y = df["Yield"].to_numpy()
    X = np.column_stack([np.ones(len(y)), x1, x2, x1 * x2, x1**2, x2**2, blk])
    beta, *_ = np.linalg.lstsq(X, y, rcond=None)
    rss = float(np.sum((y - X @ beta) ** 2))
    type3 = []
    for j in range(1, 6):
        Xr = np.delete(X, j, axis=1)
        br, *_ = np.linalg.lstsq(Xr, y, rcond=None)
        type3.append(float(np.sum((y - Xr @ br) ** 2)) - rss)
    ss_block = sum(np.sum(blk == s) * (y[blk == s].mean() - y.mean()) ** 2 for s in (1.0, -1.0))
    keys = [f"{a}|{b}|{c}" for a, b, c in zip(x1.round(9), x2.round(9), blk)]
    ss_pe = sum(float(np.sum((y[[k == g for k in keys]] - y[[k == g for k in keys]].mean()) ** 2)) for g in set(keys))
    b = beta[1:3]
    B = np.array([[beta[4], beta[3] / 2], [beta[3] / 2, beta[5]]])
    xs = -0.5 * np.linalg.solve(B, b)
    return {"beta": beta, "rss": rss, "type3": type3, "ss_block": ss_block, "ss_pe": ss_pe,
            "ss_total": float(np.sum((y - y.mean()) ** 2)), "xs": xs, "eig": np.sort(np.linalg.eigvalsh(B))[::-1],
            "y_s": beta[0] + 0.5 * b @ xs, "block_effect": beta[6]}


def test_chemreact_coefficients_match_numpy_least_squares(chemreact_json):
    ref = numpy_reference()
    coded = [c["estimate"] for c in chemreact_json["responses"]["Yield"]["coefficients"]["coded"]]
    np.testing.assert_allclose(coded, ref["beta"][:6], rtol=1e-10, atol=1e-12)
    effects = chemreact_json["responses"]["Yield"]["blocks"]["effects"]
    assert [e["level"] for e in effects] == ["B1", "B2"]
    np.testing.assert_allclose([e["effect"] for e in effects], [ref["block_effect"], -ref["block_effect"]], rtol=1e-10)


def test_chemreact_anova_sums_of_squares_match_numpy(chemreact_json):
    ref = numpy_reference()
    rows = {r["source"]: r for r in chemreact_json["responses"]["Yield"]["anova"]}
    assert rows["Block"]["F"] is None and rows["Block"]["df"] == 1
    np.testing.assert_allclose(rows["Block"]["sum_sq"], ref["ss_block"], rtol=1e-10)
    for label, ss in zip(["Time", "Temp", "Time:Temp", "Time^2", "Temp^2"], ref["type3"]):
        np.testing.assert_allclose(rows[label]["sum_sq"], ss, rtol=1e-8)
    np.testing.assert_allclose(rows["Residual"]["sum_sq"], ref["rss"], rtol=1e-10)
    assert rows["Residual"]["df"] == 7 and rows["Pure Error"]["df"] == 4 and rows["Lack of Fit"]["df"] == 3
    np.testing.assert_allclose(rows["Pure Error"]["sum_sq"], ref["ss_pe"], rtol=1e-10)
    np.testing.assert_allclose(rows["Model"]["sum_sq"], ref["ss_total"] - ref["ss_block"] - ref["rss"], rtol=1e-10)


def test_chemreact_canonical_analysis_matches_numpy(chemreact_json):
    ref = numpy_reference()
    can = chemreact_json["responses"]["Yield"]["canonical"]
    np.testing.assert_allclose(list(can["stationary_point"]["coded"].values()), ref["xs"], rtol=1e-10)
    np.testing.assert_allclose(list(can["stationary_point"]["actual"].values()), [85 + 5 * ref["xs"][0],
                                                                                 175 + 5 * ref["xs"][1]], rtol=1e-12)
    np.testing.assert_allclose(can["eigenvalues"], ref["eig"], rtol=1e-10)
    np.testing.assert_allclose(can["predicted"], ref["y_s"], rtol=1e-12)
    assert can["nature"] == "maximum" and can["inside_design_region"] is True


def test_chemreact_agrees_with_r_rsm_published_output_to_its_printed_digits(chemreact_json):
    """R rsm prints (vignette article-JSS, rsm 2.10.6; rsm/data/chemreact/rsm_published_output.txt):
    x1 0.932541, x2 0.577712, x1:x2 0.125000, x1^2 -1.308555, x2^2 -0.933442, treatment-coded intercept
    84.095427 and Block2 -4.457530; Block SS 69.531, Residuals 0.186 on 7 df, lack of fit 0.053 on 3
    (F 0.5307, p 0.6851), pure error 0.133 on 4; stationary point (0.3722954, 0.3343802), in original units
    (86.86148, 176.67190); eigenvalues -0.9233027, -1.3186949."""
    r = chemreact_json["responses"]["Yield"]
    coded = {json.dumps(c["term"]): c["estimate"] for c in r["coefficients"]["coded"]}
    est = [coded[json.dumps(t)] for t in ({"Time": 1}, {"Temp": 1}, {"Time": 1, "Temp": 1}, {"Time": 2}, {"Temp": 2})]
    np.testing.assert_allclose(est, [0.932541, 0.577712, 0.125, -1.308555, -0.933442], atol=5e-7)
    b1 = r["blocks"]["effects"][0]["effect"]
    assert coded["{}"] + b1 == pytest.approx(84.095427, abs=5e-7)       # R's intercept is block B1's
    assert -2 * b1 == pytest.approx(-4.457530, abs=5e-7)
    rows = {row["source"]: row for row in r["anova"]}
    assert round(rows["Block"]["sum_sq"], 3) == 69.531 and round(rows["Residual"]["sum_sq"], 3) == 0.186
    assert round(rows["Lack of Fit"]["sum_sq"], 3) == 0.053 and round(rows["Pure Error"]["sum_sq"], 3) == 0.133
    assert round(rows["Lack of Fit"]["F"], 4) == 0.5307 and round(rows["Lack of Fit"]["p"], 4) == 0.6851
    can = r["canonical"]
    np.testing.assert_allclose(list(can["stationary_point"]["coded"].values()), [0.3722954, 0.3343802], atol=5e-8)
    np.testing.assert_allclose(list(can["stationary_point"]["actual"].values()), [86.86148, 176.67190], atol=5e-6)
    np.testing.assert_allclose(can["eigenvalues"], [-0.9233027, -1.3186949], atol=5e-8)


def test_a_blocked_fit_json_still_loads_and_predicts_the_average_block(chemreact_json, tmp_path):
    path = tmp_path / "fit.json"
    path.write_text(json.dumps(chemreact_json))
    model = load_models(path)["Yield"]
    coded = [c["estimate"] for c in chemreact_json["responses"]["Yield"]["coefficients"]["coded"]]
    assert model.predict([[85.0, 175.0]])[0] == pytest.approx(coded[0], rel=1e-12)


# --- canonical analysis on known quadratics --------------------------------------------------------

def _coef_from(b0, b, B):
    """Coefficient vector (intercept first) in model_terms order for y = b0 + b'x + x'Bx."""
    k = len(b)
    coef = [b0]
    for t in model_terms(k, "quadratic"):
        idx = [j for j, p in enumerate(t) for _ in range(p)]
        if len(idx) == 1:
            coef.append(b[idx[0]])
        elif idx[0] == idx[1]:
            coef.append(B[idx[0], idx[0]])
        else:
            coef.append(2 * B[idx[0], idx[1]])
    return np.array(coef, dtype=float)


UNIT = [Factor("x1", -1, 1), Factor("x2", -1, 1), Factor("x3", -1, 1)]
CASES = {  # nature: (B, stationary point); eigenvalues known in closed form below
    "maximum": (np.array([[-2.0, 0.5], [0.5, -1.0]]), np.array([0.3, -0.2])),
    "minimum": (np.diag([1.0, 2.0, 3.0]) + 0.2 * (np.ones((3, 3)) - np.eye(3)), np.array([0.1, 0.4, -0.5])),
    "saddle": (np.array([[1.5, 0.25], [0.25, -0.75]]), np.array([-0.6, 0.7])),
    "ridge": (np.array([[-1.0, 0.0], [0.0, 0.0]]), np.array([0.25, 0.0])),
}


@pytest.mark.parametrize("nature", list(CASES))
def test_canonical_analysis_of_a_known_quadratic(nature):
    B, xs = CASES[nature]
    k = len(xs)
    b = -2 * B @ xs
    coef = _coef_from(7.0, b, B)
    can = canonical_analysis(model_terms(k, "quadratic"), coef, UNIT[:k])
    assert can.nature == nature
    np.testing.assert_allclose(can.stationary_coded, xs, atol=1e-9)
    if k == 2:  # eigenvalues of a symmetric 2x2 in closed form
        m, d = (B[0, 0] + B[1, 1]) / 2, np.hypot((B[0, 0] - B[1, 1]) / 2, B[0, 1])
        expected = [m + d, m - d]
    else:  # diag(1,2,3) + 0.2 (J - I): eigenvalues of a circulant-plus-diagonal, checked by the characteristic polynomial
        expected = np.sort(np.roots(np.poly(B)).real)[::-1]
        assert np.allclose(np.prod(expected), np.linalg.det(B)) and np.isclose(np.sum(expected), np.trace(B))
    np.testing.assert_allclose(can.eigenvalues, expected, atol=1e-9)
    assert can.predicted == pytest.approx(7.0 + 0.5 * b @ xs, abs=1e-9)
    for j in range(k):  # B v = lambda v
        np.testing.assert_allclose(B @ can.eigenvectors[:, j], can.eigenvalues[j] * can.eigenvectors[:, j], atol=1e-9)


def test_first_order_model_has_no_canonical_analysis_and_a_straight_path_along_the_gradient():
    terms = model_terms(2, "linear")
    coef = np.array([1.0, 3.0, -4.0])
    assert canonical_analysis(terms, coef, UNIT[:2]) is None
    path = steepest_path(terms, coef, UNIT[:2], "ascent", steps=4, step_coded=0.5)
    for p in path[1:]:
        np.testing.assert_allclose(p.coded / np.linalg.norm(p.coded), np.array([3.0, -4.0]) / 5.0, atol=1e-12)
        assert np.linalg.norm(p.coded) == pytest.approx(p.distance_coded, abs=1e-12)
    down = steepest_path(terms, coef, UNIT[:2], "descent", steps=2)
    np.testing.assert_allclose(down[2].coded, -np.array([3.0, -4.0]) / 5.0, atol=1e-12)


@pytest.mark.parametrize("nature,direction", [("saddle", "ascent"), ("maximum", "descent"), ("minimum", "ascent")])
def test_ridge_path_is_orthogonal_to_the_contours_and_climbs(nature, direction):
    """On each sphere |x| = r the path point is where the contour touches the sphere: the gradient
    b + 2Bx is parallel to x (the contour through x is orthogonal to the radius), pointing outward
    for ascent and inward for descent, and y moves monotonically along the path."""
    B, xs = CASES[nature]
    k = len(xs)
    b = -2 * B @ (xs + 0.8)  # stationary point off-centre, so the path starts with a slope
    coef = _coef_from(2.0, b, B)
    path = steepest_path(model_terms(k, "quadratic"), coef, UNIT[:k], direction, steps=6, step_coded=0.25)
    sign = 1 if direction == "ascent" else -1
    for p in path[1:]:
        assert np.linalg.norm(p.coded) == pytest.approx(p.distance_coded, abs=1e-9)
        grad = b + 2 * B @ p.coded
        cos = grad @ p.coded / (np.linalg.norm(grad) * np.linalg.norm(p.coded))
        assert sign * cos == pytest.approx(1.0, abs=1e-9)
    y = [p.predicted for p in path]
    assert np.all(sign * np.diff(y) > 0)


def test_fit_reports_the_path_in_actual_units(tmp_path):
    from conftest import run_cli
    out = tmp_path / "fit.json"
    res = run_cli("fit", CR, "--factors", "Time,Temp", "--response", "Yield", "--block", "Block", "--range",
                  "Time=80:90", "--range", "Temp=170:180", "--path", "steepest", "--steps", "3", "--json", out, "-q")
    assert res.returncode == 0, res.stderr
    pts = json.loads(out.read_text())["responses"]["Yield"]["path"]["points"]
    assert len(pts) == 4 and pts[0]["actual"] == {"Time": 85.0, "Temp": 175.0}
    for p in pts:
        assert p["actual"]["Time"] == pytest.approx(85 + 5 * p["coded"]["Time"])


def test_fit_models_api_accepts_a_block_column():
    df = pd.read_csv(CR)
    r = fit_models(df, CR_FACTORS, ["Yield"], block_column="Block").responses["Yield"]
    assert r.blocks.levels == ("B1", "B2") and r.anova[0].source == "Block"


# --- bad input --------------------------------------------------------------------------------------

def test_an_unknown_block_column_is_one_line_exit_2(rsm_cli):
    res = rsm_cli("fit", CR, "--factors", "Time,Temp", "--response", "Yield", "--block", "Day", "-q")
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "block column 'Day'" in res.stderr


def test_a_block_with_one_run_is_one_line_exit_2(rsm_cli, tmp_path):
    df = pd.read_csv(CR)
    df.loc[13, "Block"] = "B3"
    path = tmp_path / "cr.csv"
    df.to_csv(path, index=False)
    res = rsm_cli("fit", path, "--factors", "Time,Temp", "--response", "Yield", "--block", "Block", "-q")
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "has one run" in res.stderr


def test_path_steps_below_one_is_one_line_exit_2(rsm_cli):
    res = rsm_cli("fit", CR, "--factors", "Time,Temp", "--response", "Yield", "--path", "ascent", "--steps", "0", "-q")
    assert res.returncode == 2 and res.stderr.count("\n") == 1
