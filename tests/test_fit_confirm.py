"""rsm confirm: confirmation runs at chosen settings against the fit's prediction interval for the
mean of n runs (Design-Expert's Confirmation), as the paper verified its optimum in the laboratory."""
import json

import numpy as np
import pytest

from rsm import reference
from rsm.cli import main
from rsm.fit.confirm import confirm_point
from rsm.fit.model import load_models

FACTORS = "angle_deg,pull_mm_s,twist_rad_s"
AT_60 = "angle_deg=60,pull_mm_s=3,twist_rad_s=2.115"


@pytest.fixture(scope="module")
def paper_fit(tmp_path_factory):
    """The refit of the paper's Table 6 (the paper's own quadratic models)."""
    out = tmp_path_factory.mktemp("confirm") / "paper_fit.json"
    assert main(["fit", str(reference.reference_path("table6_runs.csv")), "--factors", FACTORS, "--response",
                 "force_N,time_s", "--range", "twist_rad_s=0:3.14", "-q", "--json", str(out)]) == 0
    return out


def test_for_one_run_the_interval_is_the_models_prediction_interval(paper_fit):
    model = load_models(paper_fit)["force_N"]
    point = {"angle_deg": 45.0, "pull_mm_s": 5.0, "twist_rad_s": 1.57}
    row = confirm_point(model, point, (9.0, 1))
    pred = model.predict_intervals([[45.0, 5.0, 1.57]])
    assert row.predicted == pytest.approx(pred.mean[0], rel=1e-12)
    assert (row.pi_low, row.pi_high) == pytest.approx((pred.pi_low[0], pred.pi_high[0]), rel=1e-12)


def test_the_interval_narrows_with_n_toward_the_confidence_interval_of_the_mean(paper_fit):
    model = load_models(paper_fit)["force_N"]
    point = {"angle_deg": 45.0, "pull_mm_s": 5.0, "twist_rad_s": 1.57}
    widths = [confirm_point(model, point, (9.0, n)).pi_high - confirm_point(model, point, (9.0, n)).pi_low
              for n in (1, 3, 10, 10**8)]
    assert widths == sorted(widths, reverse=True)
    pred = model.predict_intervals([[45.0, 5.0, 1.57]])
    assert widths[-1] == pytest.approx(pred.ci_high[0] - pred.ci_low[0], rel=1e-6)


def test_the_papers_models_are_confirmed_by_its_laboratory_test_at_60_degrees(paper_fit, tmp_path, capsys):
    # Section 3.2: 8.92 N and 1.04 s, each the mean of 3 runs, at 60 deg, 3 mm/s, 2.115 rad/s
    assert main(["confirm", str(paper_fit), "--at", AT_60, "--observed", "force_N=8.92", "--observed", "time_s=1.04",
                 "--n", "3", "--json", str(tmp_path / "c.json")]) == 0
    rows = {r["response"]: r for r in json.loads((tmp_path / "c.json").read_text())["rows"]}
    models = load_models(paper_fit)
    for response, observed in (("force_N", 8.92), ("time_s", 1.04)):
        r = rows[response]
        assert r["n"] == 3 and r["observed_mean"] == observed and r["confirmed"] is True
        assert r["predicted"] == pytest.approx(models[response].predict([[60, 3, 2.115]])[0], rel=1e-12)
        assert r["pi_low"] < observed < r["pi_high"]
    assert "2 of 2 confirmed." in capsys.readouterr().out


def test_a_mean_far_from_the_prediction_is_not_confirmed(paper_fit, capsys):
    assert main(["confirm", str(paper_fit), "--at", AT_60, "--observed", "force_N=30", "--n", "3"]) == 0
    out = capsys.readouterr().out
    assert "**no**" in out and "0 of 1 confirmed." in out


def test_runs_in_a_csv_are_grouped_by_their_settings(paper_fit, tmp_path):
    data = tmp_path / "runs.csv"
    data.write_text("run,angle_deg,pull_mm_s,twist_rad_s,force_N,time_s,status\n"
                    "1,60,3,2.115,8.5,1.0,ok\n2,60,3,2.115,9.3,1.1,ok\n3,60,3,2.115,8.96,1.02,ok\n"
                    "4,60,3,2.115,99,9,failed\n5,30,5,0,14.0,0.7,ok\n")
    assert main(["confirm", str(paper_fit), "--data", str(data), "--json", str(tmp_path / "c.json"), "-o",
                 str(tmp_path / "c.md")]) == 0
    rows = json.loads((tmp_path / "c.json").read_text())["rows"]
    at60 = next(r for r in rows if r["response"] == "force_N" and r["point"]["angle_deg"] == 60)
    assert at60["n"] == 3   # the failed run is left out
    assert at60["observed_mean"] == pytest.approx(np.mean([8.5, 9.3, 8.96]))
    assert at60["observed_sd"] == pytest.approx(np.std([8.5, 9.3, 8.96], ddof=1))
    assert len(rows) == 4 and (tmp_path / "c.md").read_text().startswith("# rsm confirm")


@pytest.mark.parametrize("extra, message", [
    (["--at", AT_60], "--at needs the means measured there: --observed RESPONSE=MEAN"),
    ([], "give the confirmation runs as --data CSV, or one point as --at ... --observed ..."),
    (["--at", AT_60, "--observed", "stalk_N=3"], "stalk_N is not a response of the fit (responses: force_N, time_s)"),
    (["--at", AT_60, "--observed", "force_N=8", "--n", "0"], "--n must be at least 1"),
    (["--at", AT_60, "--observed", "force_N"], "--observed 'force_N' must be RESPONSE=MEAN, e.g. force_N=8.92"),
    (["--at", "angle_deg=60", "--observed", "force_N=8"], "point 'angle_deg=60': missing factor(s) pull_mm_s, twist_rad_s"),
])
def test_bad_input_is_one_line_exit_2(paper_fit, capsys, extra, message):
    assert main(["confirm", str(paper_fit), *extra]) == 2
    assert capsys.readouterr().err.splitlines() == [f"rsm confirm: error: {message}"]


def test_a_share_fitted_on_the_logit_scale_is_refused(tmp_path, capsys):
    data = tmp_path / "rates.csv"
    rng = np.random.default_rng(0)
    lines = ["angle_deg,pull_mm_s,retention_rate,n_picked"]
    for a in (0, 30, 60, 90):
        for p in (1, 5, 10):
            lines.append(f"{a},{p},{min(1.0, 0.8 + 0.002 * a + rng.uniform(0, 0.05)):.3f},200")
    data.write_text("\n".join(lines) + "\n")
    assert main(["fit", str(data), "--factors", "angle_deg,pull_mm_s", "--response", "retention_rate", "-q",
                 "--json", str(tmp_path / "f.json")]) == 0
    capsys.readouterr()
    assert main(["confirm", str(tmp_path / "f.json"), "--at", "angle_deg=45,pull_mm_s=3", "--observed",
                 "retention_rate=0.9"]) == 2
    assert "is fitted on the logit scale" in capsys.readouterr().err


def test_a_factor_value_no_range_can_reach_is_refused_not_overflowed(paper_fit, tmp_path, capsys):
    data = tmp_path / "far.csv"
    data.write_text("angle_deg,pull_mm_s,twist_rad_s,force_N\n1e308,3,2,5\n")
    assert main(["confirm", str(paper_fit), "--data", str(data)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == [f"rsm confirm: error: {data}: column 'angle_deg' reaches beyond +-1e+15; no factor's range can "
                   "reach there"]
