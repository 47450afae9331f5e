"""The files of the demo's calibrated and retention studies (scripts/demo.sh steps 7-10), made
cheaply beside a study of tests/test_report.make_study: fits and optimisations by the real
commands on made-up responses, the calibration and the population campaigns as small JSON/CSV
files of the shapes `rsm calibrate` and `rsm run --population` write."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd

from rsm.cli import main as rsm_main

GOALS = ["--goal", "force_N=min:5:15", "--goal", "time_s=min:0.7:1.3", "--bound", "angle_deg=0:90",
         "--bound", "pull_mm_s=0:10"]
TABLE10 = "angle_deg=58.402,pull_mm_s=3,twist_rad_s=2.115"
# a 16-point design of the retention study's shape, and the retained count of 200 at each point
RETENTION_POINTS = [(45, 10, 0), (0, 5, 0), (90, 7.5, 1.57), (45, 5, 3.14), (45, 0, 1.57), (90, 5, 0), (0, 0, 1.57),
                    (90, 0, 1.57), (0, 0, 3.14), (90, 10, 0), (0, 10, 0), (90, 0, 3.14), (90, 10, 3.14),
                    (0, 10, 3.14), (60, 5, 1.57), (0, 10, 1.57)]


def _summary_rows(points, retained, n):
    from rsm.population.summary import wilson_interval

    rows = []
    for i, ((a, p, t), k) in enumerate(zip(points, retained)):
        lo, hi = wilson_interval(k, n)
        rows.append({"run": i + 1, "angle_deg": a, "pull_mm_s": p, "twist_rad_s": t, "n_apples": n, "n_picked": n,
                     "retention_rate": k / n, "retention_low95": lo, "retention_high95": hi,
                     "share_detached": k / n, "share_stalk_broken": 1 - k / n, "share_no_separation": 0.0,
                     "share_failed": 0.0, "force_N_mean": 10.0 + a / 10, "time_s_mean": 0.4 + a / 100 + t / 10})
    return pd.DataFrame(rows)


def add_demo_studies(root: Path, constant_retention: bool = False) -> Path:
    """Write the calibrated and the retention studies' files into the study ``root``."""
    reports, results = root / "reports", root / "results"
    cal_doc = {
        "command": ["rsm", "calibrate", "rsm/data/bao2024/bao2024_measured.csv"], "rsm_version": "0.1.0",
        "data": "rsm/data/bao2024/bao2024_measured.csv", "fidelity": "coarse",
        "candidates": [{"name": "layer_area"}, {"name": "fruit_weight"}], "effects_added": [],
        "ambiguous": [["fruit_weight", "layer_area"]], "parameters": {}, "solves": {"solved": 10, "reused": 0},
        "residuals": [
            {"group": "lab_tensile_normal", "quantity": "force_N", "angle_deg": 0, "pull_mm_s": 0.0833,
             "twist_rad_s": 0, "measured": 23.42, "before": 24.23, "heldout_after": 24.23},
            {"group": "chuck_60deg", "quantity": "force_N", "angle_deg": 60, "pull_mm_s": 3, "twist_rad_s": 2.115,
             "measured": 8.92, "before": 4.655, "heldout_after": 4.655},
            {"group": "chuck_60deg", "quantity": "time_s", "angle_deg": 60, "pull_mm_s": 3, "twist_rad_s": 2.115,
             "measured": 1.04, "before": 0.0719, "heldout_after": 0.0719}]}
    (reports / "calibrate.json").write_text(json.dumps(cal_doc))
    res = pd.read_csv(results / "bao2024.csv")
    res["force_N"] = res["force_N"] * (0.5 + res["angle_deg"] / 180)
    res["outcome"] = "detached"
    cal_results = results / "bao2024_calibrated.csv"
    res.to_csv(cal_results, index=False)
    shutil.copy(results / "bao2024.factors.json", results / "bao2024_calibrated.factors.json")
    factors = ["--factors", "angle_deg,pull_mm_s,twist_rad_s"]
    assert rsm_main(["fit", str(cal_results), *factors, "--response", "force_N", "--response", "time_s", "-q",
                     "--json", str(reports / "calibrated_fit.json")]) == 0
    for name, twist in (("calibrated_optimise", "0:3.14"), ("calibrated_optimise_printed", "0:1.57")):
        assert rsm_main(["optimise", str(reports / "calibrated_fit.json"), *GOALS, "--bound", f"twist_rad_s={twist}",
                         "--at", TABLE10, "--no-plot", "-q", "--json", str(reports / f"{name}.json")]) == 0
    retained = [200] * 16 if constant_retention else [200, 188, 200, 200, 199, 196, 200, 200, 200, 197, 180, 200,
                                                      200, 195, 200, 192]
    points = _summary_rows(RETENTION_POINTS, retained, 200)
    retention = results / "retention.csv"
    points.to_csv(retention, index=False)
    (results / "retention.factors.json").write_text((results / "bao2024.factors.json").read_text())
    pop = {"file": "rsm/data/bao2024/population_red_fuji_strengths.toml", "name": "test population", "samples": 200,
           "seed": 0, "params": {"stalk_failure_stress_MPa": {"dist": "lognormal", "mean": 5.56, "sd": 0.378},
                                 "layer_normal_strength_MPa": {"dist": "lognormal", "mean": 4.283, "sd": 0.291}}}
    run_doc = {"command": ["rsm", "run", "designs/retention.csv"], "rsm_version": "0.1.0", "rows": 16, "runs": 3200,
               "fidelity": "coarse", "params_file": "results/bao2024_calibrated.toml", "population": pop}
    (reports / "retention_run.json").write_text(json.dumps(run_doc))
    (reports / "retention_design.json").write_text(json.dumps({"kind": "optimal", "d_efficiency_percent": 40.6}))
    postures = [("calibrated_optimum", (85.0, 5.0, 1.6), 200), ("table10", (58.402, 3.0, 2.115), 188)]
    if not constant_retention:
        assert rsm_main(["fit", str(retention), *factors, "--response", "retention_rate", "--response",
                         "time_s_mean", "-q", "--json", str(reports / "retention_fit.json")]) == 0
        assert rsm_main(["optimise", str(reports / "retention_fit.json"), "--goal", "retention_rate=max:0.9:1",
                         "--goal", "time_s_mean=min:0.7:1.3", "--bound", "angle_deg=0:90", "--bound",
                         "pull_mm_s=0:10", "--bound", "twist_rad_s=0:3.14", "--at", TABLE10, "--no-plot", "-q",
                         "--json", str(reports / "retention_optimise.json")]) == 0
        postures.insert(0, ("retention_optimum", (60.0, 5.0, 1.57), 199))
    frame = _summary_rows([p for _, p, _ in postures], [k for *_, k in postures], 200)
    frame["run"] = [name for name, *_ in postures]
    frame.to_csv(results / "retention_postures.csv", index=False)
    angles = np.arange(7.5, 90, 15.0)
    p2p = _summary_rows([(a, 5.0, 0.0) for a in angles], [34, 30, 25, 22, 27, 31], 34)
    p2p["run"] = [f"p2p_{a}" for a in angles]
    p2p.to_csv(results / "retention_point_to_point.csv", index=False)
    return root
