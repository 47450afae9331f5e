"""Calibrating on one part of a data set and predicting the other (acceptance 3's procedure), on
the closed-form double: an effect learnt from the pull-only rows carries over to the twist rows."""
import numpy as np
import pytest

from rsm.calibrate import analytic_double as ad
from rsm.calibrate.loop import Settings
from rsm.calibrate.synthetic import design_conditions, synthetic_measurements
from rsm.calibrate.transfer import rms_relative, split_by_twist, transfer


def test_an_effect_fitted_on_the_pull_only_rows_brings_the_twist_rows_closer():
    data = synthetic_measurements(ad.predictor(), design_conditions(), {"rate_beta": 0.2}, seed=4, relative_noise=0.02)
    train, test = split_by_twist(data)
    assert all(r.condition.twist_rad_s == 0 for r in train.rows) and all(r.condition.twist_rad_s for r in test.rows)
    out = transfer(train, test, ad.predictor(), tuple(ad.EFFECTS.values()), settings=Settings(relative_noise=0.02))
    assert out["calibration"].effects_added[0]["effect"] == "rate_strength"
    before, after = out["test_before"]["force_N"]["rms_rel"], out["test_after"]["force_N"]["rms_rel"]
    assert after < 0.5 * before and after < 0.05
    assert len(out["rows"]) == len(test.rows)


def test_rows_the_model_does_not_answer_are_counted_not_dropped():
    data = synthetic_measurements(ad.predictor(), design_conditions()[:4], {}, seed=1)
    got = rms_relative(data.rows, np.array([r.value * 1.1 if i else np.nan for i, r in enumerate(data.rows)]))
    total = sum(v["n"] + v["missing"] for v in got.values())
    assert total == len(data.rows) and sum(v["missing"] for v in got.values()) == 1
    assert all(v["rms_rel"] == pytest.approx(0.1) for v in got.values())
