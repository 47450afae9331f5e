"""rsm fit --path ... --path-design NEXT.csv: the path of steepest ascent or descent written as the
next design to run (sequential experimentation: a first-order fit, then runs along the path)."""
import csv
import json

import numpy as np
import pytest

from doubles.harness import FAKE
from rsm.cli import main
from rsm.factors import read_sidecar

FACTORS = (("angle_deg", 30.0, 60.0), ("pull_mm_s", 2.0, 6.0))
TRUE = (8.0, -1.5, 0.75)   # force_N = 8 - 1.5 a + 0.75 p in coded units: steepest descent along (1.5, -0.75)


def screening_data(tmp_path):
    """A 2^2 factorial with a centre run over angle and pull, a known plane plus small noise, and
    twist fixed; its factor ranges in the sidecar as rsm design writes it."""
    design = tmp_path / "designs" / "ff.csv"
    args = ["design", "--type", "full-factorial", "--center", "1", "-o", str(design)]
    for name, low, high in FACTORS:
        args += ["--factor", f"{name}:{low:g}:{high:g}"]
    assert main(args) == 0
    rows = list(csv.DictReader(open(design)))
    rng = np.random.default_rng(1)
    data = tmp_path / "ff_results.csv"
    with open(data, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["run", "angle_deg", "pull_mm_s", "twist_rad_s", "force_N", "time_s", "status"])
        for r in rows:
            a = (float(r["angle_deg"]) - 45) / 15
            p = (float(r["pull_mm_s"]) - 4) / 2
            w.writerow([r["run"], r["angle_deg"], r["pull_mm_s"], 0, TRUE[0] + TRUE[1] * a + TRUE[2] * p
                        + rng.normal(0, 0.01), 1 + 0.1 * a + rng.normal(0, 0.01), "ok"])
    (tmp_path / "ff_results.factors.json").write_text(design.with_suffix("").with_suffix(".factors.json").read_text())
    return data


def fit(data, *extra):
    return main(["fit", str(data), "--factors", "angle_deg,pull_mm_s", "--model", "linear", "-q", *map(str, extra)])


def test_the_path_design_holds_the_path_points_after_the_centre_in_actual_units(tmp_path):
    data = screening_data(tmp_path)
    out = tmp_path / "next.csv"
    assert fit(data, "--response", "force_N", "--path", "descent", "--steps", "4", "--path-design", out,
               "--json", tmp_path / "fit.json") == 0
    rows = list(csv.DictReader(open(out)))
    assert list(rows[0]) == ["run", "angle_deg", "pull_mm_s"]
    path = json.loads((tmp_path / "fit.json").read_text())["responses"]["force_N"]["path"]
    ahead = [p for p in path["points"] if p["distance_coded"] > 0]
    assert [int(r["run"]) for r in rows] == [1, 2, 3, 4]
    for row, point in zip(rows, ahead):
        for name in ("angle_deg", "pull_mm_s"):
            assert float(row[name]) == pytest.approx(point["actual"][name], rel=1e-9)
    record = json.loads((tmp_path / "fit.json").read_text())["path_design"]
    assert record == {"path": str(out), "response": "force_N", "direction": "descent", "runs": 4}


def test_a_first_order_path_of_descent_runs_against_the_gradient(tmp_path):
    data = screening_data(tmp_path)
    out = tmp_path / "next.csv"
    assert fit(data, "--response", "force_N", "--path", "descent", "--steps", "3", "--path-design", out) == 0
    rows = list(csv.DictReader(open(out)))
    coded = np.array([[(float(r["angle_deg"]) - 45) / 15, (float(r["pull_mm_s"]) - 4) / 2] for r in rows])
    direction = -np.array(TRUE[1:]) / np.linalg.norm(TRUE[1:])
    np.testing.assert_allclose(coded, np.outer([0.5, 1.0, 1.5], direction), atol=0.01)


def test_the_path_design_keeps_the_fitted_ranges_so_both_designs_code_alike(tmp_path):
    data = screening_data(tmp_path)
    out = tmp_path / "next.csv"
    assert fit(data, "--response", "force_N", "--path", "descent", "--path-design", out) == 0
    assert [(f.name, f.low, f.high) for f in read_sidecar(out)] == list(FACTORS)


def test_the_path_design_runs_through_rsm_run(tmp_path):
    data = screening_data(tmp_path)
    out = tmp_path / "next.csv"
    assert fit(data, "--response", "force_N", "--path", "ascent", "--steps", "2", "--path-design", out) == 0
    assert main(["run", str(out), "--input", "twist_rad_s=0", "-o", str(tmp_path / "r.csv"), "--solver", FAKE,
                 "--workers", "1"]) == 0
    assert [r["status"] for r in csv.DictReader(open(tmp_path / "r.csv"))] == ["ok", "ok"]


def test_the_line_says_where_the_path_leaves_the_fitted_ranges(tmp_path, capsys):
    data = screening_data(tmp_path)
    assert fit(data, "--response", "force_N", "--path", "descent", "--steps", "6", "--path-design",
               tmp_path / "next.csv") == 0   # out to coded distance 3: angle +2.7, pull -1.3
    line = capsys.readouterr().out.strip().splitlines()[-1]
    assert line.startswith(f"wrote {tmp_path / 'next.csv'} (6 runs along the path of steepest descent of force_N")
    assert "angle_deg up to" in line and "pull_mm_s down to" in line and "(fitted 30 to 60)" in line


@pytest.mark.parametrize("extra, message", [
    (("--response", "force_N", "--path-design", "NEXT"), "--path-design writes the points of --path; give --path "
                                                         "ascent or descent"),
    (("--response", "force_N", "--path", "ascent", "--path-response", "force_N"),
     "--path-response chooses the path --path-design writes; give --path-design CSV"),
    (("--response", "force_N,time_s", "--path", "ascent", "--path-design", "NEXT"),
     "--path-design: 2 responses have a path (force_N, time_s); choose one with --path-response"),
    (("--response", "force_N", "--path", "ascent", "--path-design", "NEXT", "--path-response", "time_s"),
     "--path-response time_s is not a fitted response (fitted: force_N)"),
])
def test_a_path_design_asked_wrongly_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys, extra, message):
    data = screening_data(tmp_path)
    out = tmp_path / "next.csv"
    capsys.readouterr()
    assert fit(data, *[str(out) if e == "NEXT" else e for e in extra], "--json", tmp_path / "fit.json") == 2
    assert capsys.readouterr().err.splitlines() == [f"rsm fit: error: {message}"]
    assert not out.exists() and not (tmp_path / "fit.json").exists()


def test_an_existing_design_is_replaced_only_with_force(tmp_path, capsys):
    data = screening_data(tmp_path)
    out = tmp_path / "next.csv"
    out.write_text("run,angle_deg\n1,10\n")
    capsys.readouterr()
    assert fit(data, "--response", "force_N", "--path", "ascent", "--path-design", out) == 2
    assert capsys.readouterr().err.splitlines() == [f"rsm fit: error: {out} exists; pass --force to replace it"]
    assert out.read_text() == "run,angle_deg\n1,10\n"
    assert fit(data, "--response", "force_N", "--path", "ascent", "--path-design", out, "--force") == 0
    assert len(list(csv.DictReader(open(out)))) == 10
