"""The calibration loop's statistics on a closed-form double of the solver (fast, seeded):
a planted effect is named first and recovered, null data add nothing, an aliased pair is ambiguous."""
import json
import math

import numpy as np
import pytest

from rsm.calibrate import analytic_double as ad
from rsm.calibrate.loop import Settings, calibrate
from rsm.calibrate.measurements import Condition, Measurement, MeasurementSet
from rsm.calibrate.quantities import sweep_extremum
from rsm.calibrate.synthetic import design_conditions, synthetic_measurements
from rsm.errors import RsmInputError

CANDIDATES = tuple(ad.EFFECTS.values())
SETTINGS = Settings(relative_noise=0.05)


def conditions():
    """The 36 design points of the study plus pure pulls at 0 and 90 deg."""
    return design_conditions()


def run(planted, seed, candidates=CANDIDATES):
    data = synthetic_measurements(ad.predictor(), conditions(), planted, seed=seed)
    return calibrate(data, ad.predictor(), candidates, settings=SETTINGS)


@pytest.mark.parametrize("effect, parameter, value", [
    ("angle_dip", "dip_depth", 0.3), ("grip_compliance", "grip_compliance_mm_N", 0.05),
    ("rate_strength", "rate_beta", 0.2), ("twist_coupling", "twist_coupling_N_s", 1.5)])
def test_a_planted_effect_is_named_first_recovered_within_15_percent_and_halves_the_heldout_error(
        effect, parameter, value):
    for seed in (11, 12):
        result = run({parameter: value}, seed)
        first = result.effects_added[0]
        assert first["effect"] == effect
        assert first["parameters"][parameter] == pytest.approx(value, rel=0.15)
        low, high = first["interval"][parameter]
        assert low <= first["parameters"][parameter] <= high
        assert first["heldout_rmse_after"] < 0.5 * first["heldout_rmse_before"]


def test_null_data_add_nothing_in_at_least_9_of_10_seeds():
    added = [len(run({}, seed).effects_added) for seed in range(10)]
    assert sum(n == 0 for n in added) >= 9, added


def test_two_effects_the_data_cannot_tell_apart_are_reported_ambiguous_and_neither_is_added():
    result = run({"strength_scale": 1.3}, seed=3)
    assert result.ambiguous == (("layer_area", "layer_strength"),)
    assert result.effects_added == ()
    assert {r["effect"] for r in result.rejected}.isdisjoint({"layer_area", "layer_strength"})


def test_with_add_best_an_ambiguous_pair_still_gets_one_effect_added_and_reported():
    data = synthetic_measurements(ad.predictor(), conditions(), {"strength_scale": 1.3}, seed=3)
    result = calibrate(data, ad.predictor(), CANDIDATES, settings=Settings(relative_noise=0.05, ambiguity="add_best"))
    assert result.ambiguous == (("layer_area", "layer_strength"),)
    assert result.effects_added[0]["effect"] in {"layer_area", "layer_strength"}


def test_an_effect_the_candidates_lack_leaves_unexplained_residuals_and_nothing_is_added_for_it():
    # the measured force at 45 deg is 40% above the model, a pattern no candidate produces
    cond = conditions()
    data = synthetic_measurements(ad.predictor(), cond, {}, seed=5, relative_noise=0.02)
    rows = tuple(Measurement(r.line, r.condition, r.quantity, r.value * (1.4 if r.condition.angle_deg == 45
                             and r.quantity == "force_N" else 1.0), None, None, r.source, r.group) for r in data.rows)
    result = calibrate(MeasurementSet("<x>", rows), ad.predictor(), CANDIDATES, settings=Settings(relative_noise=0.02))
    flagged = {(u["angle_deg"], u["quantity"]) for u in result.unexplained}
    assert (45.0, "force_N") in flagged
    assert all(angle == 45.0 for angle, _ in flagged)


def test_the_result_has_issue_13s_json_contract_and_serialises():
    result = run({"dip_depth": 0.3}, seed=1)
    data = json.loads(json.dumps(result.to_json(), allow_nan=False))
    assert {"effects_added", "ambiguous", "rejected", "residuals", "error_before", "error_after",
            "unexplained"} <= set(data)
    entry = data["effects_added"][0]
    assert {"effect", "parameters", "interval", "heldout_rmse_before", "heldout_rmse_after"} <= set(entry)
    for q in ("force_N", "time_s"):
        assert set(data["error_before"][q]) >= {"rmse", "rel_rmse", "heldout_rmse", "heldout_rel_rmse"}
    assert data["error_after"]["force_N"]["heldout_rel_rmse"] < data["error_before"]["force_N"]["heldout_rel_rmse"]
    res = data["residuals"][0]
    assert {"angle_deg", "pull_mm_s", "twist_rad_s", "quantity", "measured", "before", "after", "weighting"} <= set(res)
    assert res["weighting"] == "relative"
    assert {r["effect"] for r in data["rejected"]} == set(ad.EFFECTS) - {"angle_dip"}


def test_rows_with_an_sd_are_weighted_by_it_and_the_others_relatively():
    rows = (Measurement(2, Condition(0.0, 5.0, 0.0), "force_N", 25.0, 1.0, 4, "lab", "a"),
            Measurement(3, Condition(90.0, 5.0, 0.0), "force_N", 12.0, None, None, "lab", "b"))
    result = calibrate(MeasurementSet("<x>", rows), ad.predictor(), (), settings=SETTINGS)
    sd_row, rel_row = result.residuals
    assert sd_row["weighting"] == "sd" and sd_row["sigma"] == pytest.approx(0.5)
    assert rel_row["weighting"] == "relative" and rel_row["sigma"] == pytest.approx(0.05 * 12.0)


def test_without_an_sd_or_replicates_the_relative_noise_must_be_given():
    rows = (Measurement(2, Condition(0.0, 5.0, 0.0), "force_N", 25.0, None, None, "lab", "a"),)
    with pytest.raises(RsmInputError, match="no replicates"):
        calibrate(MeasurementSet("<x>", rows), ad.predictor(), ())


def test_the_relative_noise_is_estimated_from_replicates_when_not_given():
    values = [26.14, 25.79, 23.86]
    rows = tuple(Measurement(i + 2, Condition(0.0, 5.0, 0.0), "force_N", v, None, 1, "orchard", "o")
                 for i, v in enumerate(values))
    result = calibrate(MeasurementSet("<x>", rows), ad.predictor(), ())
    mean = np.mean(values)
    expected = math.sqrt(sum(((v - mean) / mean) ** 2 for v in values) / 2)
    assert result.noise["relative_noise"] == pytest.approx(expected) and result.noise["source"] == "replicates (2 dof)"


def test_a_sweep_quantity_is_the_refined_extremum_of_the_curve():
    angles = [0, 10, 20, 30, 40]
    assert sweep_extremum(angles, [(a - 23.0) ** 2 for a in angles], "argmin") == pytest.approx(23.0)
    assert sweep_extremum(angles, [-((a - 31.0) ** 2) for a in angles], "argmax") == pytest.approx(31.0)
    assert sweep_extremum(angles, [5, 4, 3, 2, 1], "argmin") == 40
    assert sweep_extremum(angles, [5, None, 3, 2, 1], "argmin") is None


def test_the_predictor_is_never_asked_the_same_request_twice_in_one_calibration():
    asked = []

    class Recording:
        def predict(self, requests):
            asked.extend((tuple(sorted(p.items())), inputs) for p, inputs in requests)
            return ad.predictor().predict(requests)

    data = synthetic_measurements(ad.predictor(), conditions()[:8], {"dip_depth": 0.3}, seed=0)
    result = calibrate(data, Recording(), CANDIDATES[:3], settings=SETTINGS)
    assert len(asked) == len(set(asked)) == result.predictions > 0


def test_a_planted_discrete_effect_is_named_first_with_its_setting():
    candidates = CANDIDATES + (ad.TILT_HELD,)
    for seed in (21, 22):
        result = run({"tilt_free": 0.0}, seed, candidates)
        first = result.effects_added[0]
        assert first["effect"] == "fruit_tilt" and first["parameters"] == {"tilt_free": 0.0}
        assert first["heldout_rmse_after"] < 0.5 * first["heldout_rmse_before"]
    nulls = [run({}, seed, candidates).effects_added for seed in range(5)]
    assert all("fruit_tilt" not in [a["effect"] for a in added] for added in nulls)


def test_the_solver_effect_registry_converts_to_loop_effects_with_the_same_bounds():
    from rsm.calibrate.effects import from_solver_effect
    from solver.candidates import registry

    for spec in registry().values():
        effect = from_solver_effect(spec)
        assert effect.name == spec.name and effect.off_values() == tuple(p.off for p in spec.parameters)
    assert from_solver_effect(registry()["fruit_tilt"]).discrete


def _step(name, cost, drop, heldout_rmse):
    """A step of the loop as `choose` sees it: its fit's residual sum, its drop, its held-out error."""
    from types import SimpleNamespace

    from rsm.calibrate.loop import _Step

    step = _Step(SimpleNamespace(name=name))
    step.fit = SimpleNamespace(cost=cost)
    step.lr = drop
    step.extra = {"chi2_threshold": 6.0}
    step.heldout_rmse = heldout_rmse
    return step


def test_a_candidate_whose_heldout_error_does_not_improve_is_never_a_tie():
    from rsm.calibrate.loop import choose

    # both fit far beyond noise and within 1 of each other in sample; only the first improves held out (21.07)
    good, overfit = _step("fruit_weight", 100.0, 50.0, 15.7), _step("layer_area", 100.5, 49.5, 25.8)
    best, rivals, tied = choose([good, overfit], heldout=21.07, margin=3.84)
    assert best is good and rivals == [] and tied == []


def test_two_candidates_that_both_pass_both_tests_and_fit_alike_are_tied():
    from rsm.calibrate.loop import choose

    first, second = _step("a", 100.0, 50.0, 15.7), _step("b", 101.0, 49.0, 15.9)
    far = _step("c", 120.0, 30.0, 16.0)          # passes both, but fits worse by more than the margin
    noise = _step("d", 100.2, 5.0, 10.0)         # within the margin but inside noise (drop 5 < 6)
    best, rivals, tied = choose([second, far, first, noise], heldout=21.07, margin=3.84)
    assert best is first and tied == [second] and set(r.effect.name for r in rivals) == {"b", "c"}
    assert choose([noise], heldout=21.07, margin=3.84) == (None, [], [])


def test_a_rival_that_fits_far_better_in_sample_but_worse_held_out_is_not_a_tie():
    from rsm.calibrate.loop import choose

    # the paper's chuck data: grip_slip drops the residual sum by 758, fruit_weight by 113, but
    # fruit_weight's held-out error is the lower; the held-out error decides, and that is no tie
    slip, weight = _step("grip_slip", 2886.6, 757.9, 16.03), _step("fruit_weight", 3531.2, 113.3, 15.88)
    best, rivals, tied = choose([slip, weight], heldout=16.13, margin=3.84)
    assert best is weight and rivals == [slip] and tied == []


class _ZeroForce:
    """A predictor whose force is round-off (a pure twist about the stalk's axis) and time 0.4 s."""

    def predict(self, requests):
        return [{"force_N": 1e-12 * (1 + params.get("nudge", 0.0)), "time_s": 0.4} for params, _ in requests]


def test_a_round_off_force_is_measured_to_the_instruments_resolution_not_to_five_percent_of_nothing():
    from rsm.calibrate.noise import noise_model
    from rsm.calibrate.synthetic import RESOLUTION
    conds = [(0.0, 0.0, 3.14)] * 400
    data = synthetic_measurements(_ZeroForce(), conds, {}, seed=2, resolution=RESOLUTION)
    force = np.array([r.value for r in data.rows if r.quantity == "force_N"])
    assert abs(np.std(force) / RESOLUTION["force_N"] - 1) < 0.15 and abs(np.mean(force)) < 0.002
    sigma = noise_model(data, 0.05).sigma[[r.quantity == "force_N" for r in data.rows]]
    assert np.all(sigma >= RESOLUTION["force_N"])
    # a round-off change of the prediction (100% of 1e-12 N) moves no weighted residual beyond 1e-9
    z = lambda pred: (pred - force) / sigma  # noqa: E731
    assert np.max(np.abs(z(np.full_like(force, 2e-12)) - z(np.full_like(force, 1e-12)))) < 1e-9


def test_the_floor_leaves_the_relative_noise_draws_as_they_were():
    from rsm.calibrate.synthetic import RESOLUTION
    conds = conditions()
    plain = synthetic_measurements(ad.predictor(), conds, {}, seed=7)
    floored = synthetic_measurements(ad.predictor(), conds, {}, seed=7, resolution=RESOLUTION)
    for a, b in zip(plain.rows, floored.rows):
        assert a.sd is None and b.sd is not None
        assert abs(a.value - b.value) < 6 * RESOLUTION[a.quantity]


def _vanishing_at_90(params, inputs):
    """The double, with an effect that lengthens the 90 deg times up to 1.6x (vanish 0-0.2) and
    beyond 0.2 leaves them without a value (no separation)."""
    out = ad.predict_point({k: v for k, v in params.items() if k != "vanish"}, inputs)
    vanish = params.get("vanish", 0.0)
    if inputs[0] == 90.0:
        out["time_s"] = None if vanish > 0.2 else out["time_s"] * (1.0 + 3.0 * vanish)
    return out


def _vanishing_case(time_factor: float = 3.0):
    from rsm.calibrate.effects import Effect, EffectParameter
    from rsm.calibrate.predict import PointwisePredictor
    # the 90 deg times are measured time_factor x the model's (3: tens of sd off, beyond what the effect
    # reaches before it vanishes; 1.5: within it, at vanish = 1/6)
    data = synthetic_measurements(ad.predictor(), conditions(), {}, seed=5, relative_noise=0.02)
    rows = tuple(Measurement(r.line, r.condition, r.quantity, r.value * (time_factor if r.condition.angle_deg == 90
                             and r.quantity == "time_s" else 1.0), None, None, r.source, r.group) for r in data.rows)
    vanishing = Effect("vanishing", "longer, then no separation at 90 deg", (EffectParameter("vanish", 0.0, 1.0, 0.0),))
    predictor = PointwisePredictor(_vanishing_at_90, {"force_N", "time_s", "failure_displacement_mm"})
    return MeasurementSet("<x>", rows), predictor, vanishing


def test_a_candidate_is_not_added_for_making_a_badly_predicted_row_lose_its_value():
    # a row without a value costs MISSING_Z (10 sd) in a fit, less than these rows' misses, so the fit
    # walks past vanish = 0.2 into no separation: that is no better fit, and the candidate is rejected
    data, predictor, vanishing = _vanishing_case()
    result = calibrate(data, predictor, (vanishing,), settings=Settings(relative_noise=0.02))
    assert result.effects_added == ()
    (rejected,) = result.rejected
    assert rejected["effect"] == "vanishing" and "gives no value for line(s)" in rejected["reason"]
    assert any(u["angle_deg"] == 90.0 and u["quantity"] == "time_s" for u in result.unexplained)


def _refused_at_90(params, inputs):
    """``_vanishing_at_90`` as a solver reports it: a status and a reason with the missing value."""
    out = _vanishing_at_90(params, inputs)
    if out["time_s"] is None:
        out.update(status="failed", reason="the solver refuses vanish > 0.2")
    return out


def test_a_refused_candidate_names_each_lost_line_with_the_solvers_reason():
    from rsm.calibrate.predict import PointwisePredictor
    data, _, vanishing = _vanishing_case()
    predictor = PointwisePredictor(_refused_at_90, {"force_N", "time_s", "failure_displacement_mm"})
    result = calibrate(data, predictor, (vanishing,), settings=Settings(relative_noise=0.02))
    (rejected,) = result.rejected
    lines = [str(r.line) for r in data.rows if r.condition.angle_deg == 90.0 and r.quantity == "time_s"]
    assert f"line(s) {', '.join(lines)} (failed: the solver refuses vanish > 0.2)" in rejected["reason"]


def test_a_closed_form_model_without_a_status_is_said_to_give_no_value():
    data, predictor, vanishing = _vanishing_case()
    result = calibrate(data, predictor, (vanishing,), settings=Settings(relative_noise=0.02))
    (rejected,) = result.rejected
    assert "(no value)" in rejected["reason"] and "failed" not in rejected["reason"]


def test_a_fit_starts_from_the_best_grid_point_that_keeps_every_predicted_row():
    from rsm.calibrate.fitting import Problem
    from rsm.calibrate.noise import noise_model
    from rsm.calibrate.predict import Evaluator
    data, predictor, vanishing = _vanishing_case()
    y = np.array([r.value for r in data.rows])
    problem = Problem(Evaluator(data, predictor), y, noise_model(data, 0.02).sigma, (vanishing,))
    everything = np.ones(len(y), bool)
    # 15 points over 0-1: 0.143 is the last that keeps the 90 deg times; unguarded, a lost row wins
    assert problem.scan_start(np.zeros(1), slice(0, 1), 15, keep=everything)[0] == pytest.approx(2 / 14)
    assert problem.scan_start(np.zeros(1), slice(0, 1), 15)[0] > 0.2


def test_the_report_counts_the_rows_the_model_gives_no_value_for_beside_the_errors():
    from rsm.calibrate.report import markdown
    data, predictor, _ = _vanishing_case()
    result = calibrate(data, predictor, (), base={"vanish": 0.5}, settings=Settings(relative_noise=0.02))
    lost = sum(r.condition.angle_deg == 90.0 and r.quantity == "time_s" for r in data.rows)
    assert result.error_before["time_s"]["missing"] == lost > 0
    row = next(line for line in markdown(result.to_json()).splitlines() if line.startswith("| time_s |"))
    assert f"no value: {lost} -> {lost}, held out {lost} -> {lost}" in row


def test_the_report_says_the_noise_model_in_words_not_as_a_record():
    from rsm.calibrate.report import markdown, noise_text
    assert noise_text({"relative_noise": 0.068, "source": "replicates (4 dof)", "weighting": {"sd": 2, "relative": 12}}) \
        == ("2 rows weighted by their own sd (standard error sd / sqrt(n)); 12 rows without an sd weighted by a "
            "relative noise of 6.8% of the value (standard error that / sqrt(n); estimated from replicates (4 dof)).")
    assert noise_text({"relative_noise": None, "source": "unused", "weighting": {"sd": 1, "relative": 0}}) \
        == "1 row weighted by its own sd (standard error sd / sqrt(n))."
    data, predictor, _ = _vanishing_case()
    result = calibrate(data, predictor, (), base={"vanish": 0.5}, settings=Settings(relative_noise=0.02))
    line = next(x for x in markdown(result.to_json()).splitlines() if x.startswith("Noise:"))
    assert "{" not in line and "relative noise of 2% of the value" in line and "as given" in line


def test_a_sweep_row_without_a_value_is_explained_by_the_first_angle_whose_run_has_none():
    from rsm.calibrate.predict import Evaluator, PointwisePredictor
    from rsm.calibrate.quantities import SWEEP_ANGLES_DEG

    def refuses_the_steep_angles(params, inputs):
        out = ad.predict_point(params, inputs)
        if inputs[0] >= 70.0:
            out.update(force_N=None, status="no_separation", reason="no separation within 3 s")
        return out
    rows = (Measurement(2, Condition(0.0, 3.0, 2.1), "force_argmin_angle_deg", 50.0, 5.0, None, "x", "trend"),
            Measurement(3, Condition(0.0, 3.0, 2.1), "time_s", 1.0, 0.1, None, "x", "point"))
    evaluator = Evaluator(MeasurementSet("<x>", rows), PointwisePredictor(refuses_the_steep_angles))
    predicted = evaluator.predict([{}])[0]
    assert math.isnan(predicted[0]) and not math.isnan(predicted[1])
    first = min(a for a in SWEEP_ANGLES_DEG if a >= 70.0)
    assert evaluator.why({}, 0) == f"no_separation at {first:g} deg: no separation within 3 s"
    assert evaluator.why({}, 1) == ""


def test_an_added_effects_record_shows_which_rows_carry_its_drop_and_they_add_up_to_it():
    from rsm.calibrate.report import markdown
    data, predictor, vanishing = _vanishing_case(time_factor=1.5)
    result = calibrate(data, predictor, (vanishing,), settings=Settings(relative_noise=0.02))
    (added,) = result.effects_added
    assert added["parameters"]["vanish"] == pytest.approx(1 / 6, rel=0.1)
    carried = {d["line"] for d in added["drop_by_line"]}
    assert carried == {r.line for r in data.rows if r.condition.angle_deg == 90.0 and r.quantity == "time_s"}
    assert sum(d["drop"] for d in added["drop_by_line"]) == pytest.approx(added["chi2_drop"], rel=1e-9)
    page = markdown(result.to_json())
    first = added["drop_by_line"][0]
    assert f"{first['line']}: {100 * first['drop'] / added['chi2_drop']:.0f}%" in page


def test_a_sweeps_second_extremum_and_its_gap_are_found():
    from rsm.calibrate.quantities import sweep_runner_up
    angles = (0.0, 10.0, 20.0, 30.0, 40.0)
    assert sweep_runner_up(angles, [5.0, 4.0, 4.5, 4.1, 4.2], "argmin") == {"angle_deg": 30.0, "gap_rel": pytest.approx(0.025)}
    assert sweep_runner_up(angles, [5.0, 4.0, 3.0, 2.0, 1.0], "argmin") is None
    assert sweep_runner_up(angles, [1.0, 2.0, 1.5, 3.0, 2.0], "argmax") == {"angle_deg": 10.0, "gap_rel": pytest.approx(1 / 3)}
    assert sweep_runner_up(angles, [1.0, None, 1.5, 3.0, 2.0], "argmax") is None


def test_the_report_shows_how_well_each_sweep_rows_extremum_is_defined():
    from rsm.calibrate.predict import PointwisePredictor
    from rsm.calibrate.quantities import SWEEP_ANGLES_DEG
    from rsm.calibrate.report import markdown

    def two_minima(params, inputs):  # a force curve with minima at 30 deg and 80 deg, 1% apart
        a = inputs[0]
        return {"force_N": 10.0 + min((a - 30.0) ** 2, (a - 80.0) ** 2 + 10.0) / 100.0, "time_s": 1.0}
    rows = (Measurement(2, Condition(0.0, 3.0, 2.1), "force_argmin_angle_deg", 50.0, 5.0, None, "x", "trend"),
            Measurement(3, Condition(60.0, 3.0, 2.1), "force_N", 10.0, None, None, "x", "point"))  # relative: 5%
    result = calibrate(MeasurementSet("<x>", rows), PointwisePredictor(two_minima), (),
                       settings=Settings(relative_noise=0.05)).to_json()
    sweep = next(r for r in result["residuals"] if r["line"] == 2)
    assert sweep["after"] == pytest.approx(30.0) and 80.0 in SWEEP_ANGLES_DEG
    assert sweep["sweep_runner_up"] == {"angle_deg": 80.0, "gap_rel": pytest.approx(0.1 / 10.0)}
    assert "| 2 | force_argmin_angle_deg | 50 | 30 | 80° | 1% (within the relative noise) |" in markdown(result)
    assert "sweep_runner_up" not in next(r for r in result["residuals"] if r["line"] == 3)
