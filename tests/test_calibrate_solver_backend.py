"""The solver-backed predictor: every solve goes through rsm.runs' store, so nothing is solved twice."""
import pytest

from doubles.fake_solver import LoadCase, load_params, simulate
from doubles.harness import FAKE
from rsm.calibrate.solver_backend import SolverPredictor
from rsm.runs import RunStore

REQUESTS = [({}, (0.0, 10.0, 0.0)), ({}, (45.0, 5.0, 1.57)), ({"strength_N": 20.0}, (0.0, 10.0, 0.0))]


def test_predictions_are_the_solvers_and_a_second_predictor_on_the_store_reuses_every_run(tmp_path):
    store = RunStore(tmp_path / "runs.sqlite")
    try:
        first = SolverPredictor(store, solver=FAKE, fidelity="coarse")
        answers = first.predict(REQUESTS)
        assert (first.solved, first.reused, first.campaigns) == (3, 0, 1)   # one campaign per batch
        for (params, inputs), answer in zip(REQUESTS, answers):
            direct = simulate(LoadCase(*inputs), load_params(params), "coarse")
            assert answer["force_N"] == direct.force_N and answer["time_s"] == direct.time_s
        again = SolverPredictor(store, solver=FAKE, fidelity="coarse")
        assert again.predict(REQUESTS) == answers
        assert (again.solved, again.reused) == (0, 3)
    finally:
        store.close()
        from rsm.runs import host
        host.close_all()


def test_different_parameters_are_different_runs_in_the_store(tmp_path):
    store = RunStore(tmp_path / "runs.sqlite")
    try:
        predictor = SolverPredictor(store, solver=FAKE, fidelity="coarse")
        a, b = predictor.predict([({}, (0.0, 10.0, 0.0)), ({"strength_N": 20.0}, (0.0, 10.0, 0.0))])
        assert a["force_N"] != b["force_N"]
        assert len(store.all_runs()) == 2
    finally:
        store.close()
        from rsm.runs import host
        host.close_all()


def test_a_calibration_through_the_store_is_repeated_without_solving_again(tmp_path):
    from rsm.calibrate.effects import Effect, EffectParameter
    from rsm.calibrate.loop import Settings, calibrate
    from rsm.calibrate.synthetic import synthetic_measurements

    strength = Effect("layer_strength", "the layer's strength", (EffectParameter("strength_N", 15.0, 30.0, 24.5),))
    conditions = [(0.0, 10.0, 0.0), (30.0, 5.0, 0.0), (60.0, 5.0, 1.57), (90.0, 10.0, 0.0), (45.0, 0.0, 3.14)]
    store = RunStore(tmp_path / "runs.sqlite")
    try:
        truth = SolverPredictor(store, solver=FAKE, fidelity="coarse")
        data = synthetic_measurements(truth, conditions, {"strength_N": 20.0}, relative_noise=0.02, seed=1)
        first = SolverPredictor(store, solver=FAKE, fidelity="coarse")
        result = calibrate(data, first, (strength,), settings=Settings(relative_noise=0.02, scan_points=4, scan_points_single=4))
        assert result.effects_added[0]["effect"] == "layer_strength"
        assert result.effects_added[0]["parameters"]["strength_N"] > 17.0
        assert first.solved > 0
        second = SolverPredictor(store, solver=FAKE, fidelity="coarse")
        again = calibrate(data, second, (strength,), settings=Settings(relative_noise=0.02, scan_points=4, scan_points_single=4))
        assert second.solved == 0 and second.reused > 0
        assert again.to_json() == result.to_json()
    finally:
        store.close()
        from rsm.runs import host
        host.close_all()


SCRIPT = """
import json, sys
from doubles.fake_solver import LoadCase, load_params, simulate
from doubles.harness import FAKE
from rsm.calibrate.effects import Effect, EffectParameter
from rsm.calibrate.loop import Settings, calibrate
from rsm.calibrate.predict import PointwisePredictor
from rsm.calibrate.solver_backend import SolverPredictor
from rsm.calibrate.synthetic import synthetic_measurements
from rsm.runs import RunStore

def direct(params, inputs):
    r = simulate(LoadCase(*inputs), load_params(params), "coarse")
    return {"force_N": r.force_N, "time_s": r.time_s}

conditions = [(0.0, 10.0, 0.0), (30.0, 5.0, 0.0), (60.0, 5.0, 1.57), (90.0, 10.0, 0.0)]
data = synthetic_measurements(PointwisePredictor(direct), conditions, {"strength_N": 20.0}, relative_noise=0.02, seed=1)
strength = Effect("layer_strength", "", (EffectParameter("strength_N", 15.0, 30.0, 24.5),))
store = RunStore(sys.argv[1])
with SolverPredictor(store, solver=FAKE, fidelity="coarse") as predictor:
    result = calibrate(data, predictor, (strength,), base={"sleep_s": 0.01},
                       settings=Settings(relative_noise=0.02, scan_points=4, scan_points_single=4))
print(json.dumps({"solved": predictor.solved, "reused": predictor.reused, "result": result.to_json()}))
"""


@pytest.mark.slow
def test_a_calibration_killed_mid_way_resumes_from_the_store_without_solving_any_run_twice(tmp_path):
    import json
    import os
    import signal
    import sqlite3
    import subprocess
    import sys
    import time

    from doubles.harness import env

    script = tmp_path / "calibrate_fake.py"
    script.write_text(SCRIPT)
    store = tmp_path / "runs.sqlite"
    command = [sys.executable, str(script), str(store)]

    def finished_runs():
        if not store.exists():
            return 0
        with sqlite3.connect(store) as db:
            try:
                return db.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
            except sqlite3.OperationalError:
                return 0

    proc = subprocess.Popen(command, env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.time() + 120
    while finished_runs() < 8 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert proc.poll() is None, "the calibration finished before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = finished_runs()
    assert before >= 8
    resumed = subprocess.run(command, env=env(), capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    second = json.loads(resumed.stdout)
    assert second["reused"] >= before
    with sqlite3.connect(store) as db:
        total, most = db.execute("SELECT COUNT(*), MAX(solves) FROM runs").fetchone()
    assert most == 1 and total == before + second["solved"]  # no run was solved twice
    again = json.loads(subprocess.run(command, env=env(), capture_output=True, text=True, timeout=300).stdout)
    assert again["solved"] == 0 and again["result"] == second["result"]
    assert second["result"]["effects_added"][0]["effect"] == "layer_strength"


def test_a_run_without_a_pick_is_answered_with_its_status_and_the_solvers_reason(tmp_path):
    store = RunStore(tmp_path / "runs.sqlite")
    try:
        predictor = SolverPredictor(store, solver=FAKE, fidelity="coarse")
        failed, no_sep = predictor.predict([({"raise_at_angle_deg": 30.0}, (30.0, 10.0, 0.0)),
                                            ({"no_sep_at_angle_deg": 45.0}, (45.0, 10.0, 0.0))])
        assert failed["force_N"] is None and failed["status"] == "failed"
        assert "injected failure at angle 30" in failed["reason"]
        assert no_sep["status"] == "no_separation" and "did not separate" in no_sep["reason"]
    finally:
        store.close()
        from rsm.runs import host
        host.close_all()
