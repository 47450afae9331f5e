"""The calibration loop on the real solver (coarse fidelity), where the conditions cannot tell two
effects apart: the tensile test's one condition, a pure pull along the stalk."""
import pytest

from rsm.calibrate.effects import from_solver_effect
from rsm.calibrate.loop import Settings, calibrate
from rsm.calibrate.solver_backend import SolverPredictor
from rsm.calibrate.synthetic import RESOLUTION, synthetic_measurements
from rsm.runs import RunStore
from rsm.runs.executors import make_executor
from solver.candidates import registry

PULL_ALONG_THE_STALK = (90.0, 5.0, 0.0)


@pytest.mark.slow
@pytest.mark.parametrize("planted", [{"layer_area_ratio": 1.1}, {"layer_rate_sensitivity": 0.08}])
def test_at_one_pull_rate_a_larger_layer_and_a_rate_strengthened_one_are_ambiguous_and_neither_is_added(
        tmp_path, planted):
    # At one rate layer_rate is one strength factor: both raise the 90 deg peak and its time alike.
    known = registry()
    pair = (from_solver_effect(known["layer_area"]), from_solver_effect(known["layer_rate"]))
    store = RunStore(tmp_path / "runs.sqlite")
    try:
        with SolverPredictor(store, lambda: make_executor(workers=1), fidelity="coarse") as predictor:
            data = synthetic_measurements(predictor, [PULL_ALONG_THE_STALK] * 3, planted, seed=3000,
                                          relative_noise=0.05, resolution=RESOLUTION)
            result = calibrate(data, predictor, pair, settings=Settings(relative_noise=0.05))
    finally:
        store.close()
    assert result.ambiguous == (("layer_area", "layer_rate"),)
    assert result.effects_added == ()
    assert result.error_after == result.error_before
