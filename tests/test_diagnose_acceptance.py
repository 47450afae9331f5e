"""Acceptance of rsm diagnose (issue 6) on seeded data sets: recovery of each planted effect type at
SNR 2, the null control, held-out error, and aliased effects reported as ambiguous.

Designs: the 36-run bao2024 design (Table 6 factor settings, coded over 0-90, 0-10, 0-3.14) and
pydoe's default 3-factor central composite design (22 runs, orthogonal alpha 1.826). Rates at
SNR 1, 2 and 3 with Clopper-Pearson intervals are in reports/diagnose_rates.md (make bench).
SNR is on the generator's default "lacking" basis: the RMS over the runs of the part of the planted
effect that the quadratic base cannot represent, over the noise sd (rsm/diagnose/simulate.py); the
bench also reports the raw-column reading at SNR 2. Known shortfalls would be strict xfails
carrying the measured numbers, so they fail loudly once fixed.
"""
from functools import lru_cache

import numpy as np
import pytest
from pydoe import ccdesign

from rsm.diagnose.simulate import Scenario, clopper_pearson, expected_key, trial
from rsm.factors import Factor
from rsm.reference import read_table

pytestmark = pytest.mark.slow

N_RECOVERY = 200
N_NULL = 500
NAMES = ["x1", "x2", "x3"]
PLANTED = ("a2b", "cube", "covariate", "drift", "block", "log")


def bao2024_design():
    runs = read_table("table6_runs.csv")
    factors = (Factor("x1", 0, 90), Factor("x2", 0, 10), Factor("x3", 0, 3.14))
    x = runs[["angle_deg", "pull_mm_s", "twist_rad_s"]].to_numpy(float)
    return np.column_stack([f.code(x[:, j]) for j, f in enumerate(factors)]), factors


def ccd_design():
    return ccdesign(3), (Factor("x1", -1, 1), Factor("x2", -1, 1), Factor("x3", -1, 1))


DESIGNS = {"bao2024": bao2024_design, "ccd": ccd_design}


@lru_cache(maxsize=None)
def outcomes(design: str, kind: str, n: int, snr: float = 2.0):
    x, factors = DESIGNS[design]()
    sc = Scenario(x, factors, kind, snr)
    return sc, [trial(sc, seed) for seed in range(n)]


def rate(flags):
    k, n = int(np.sum(flags)), len(flags)
    return k / n, clopper_pearson(k, n)


KNOWN_SHORT: dict = {}  # (design, kind) -> measured shortfall, as a strict xfail
NOT_IDENTIFIABLE = {("ccd", "a2b"), ("ccd", "cube")}  # aliased with other cubic terms in any CCD


IDENTIFIABLE = [(d, k) for d in DESIGNS for k in PLANTED if (d, k) not in NOT_IDENTIFIABLE]


def _expect_shortfall(request, shortfalls: dict, case) -> None:
    """A measured shortfall is a strict xfail: it fails the day the shortfall is gone."""
    if case in shortfalls:
        request.applymarker(pytest.mark.xfail(strict=True, reason=shortfalls[case]))


@pytest.mark.parametrize("design,kind", IDENTIFIABLE)
def test_planted_effect_is_the_first_added_in_80_percent_at_snr_2(design, kind, request):
    _expect_shortfall(request, KNOWN_SHORT, (design, kind))
    sc, outs = outcomes(design, kind, N_RECOVERY)
    key = expected_key(sc, NAMES)
    r, (lo, hi) = rate([o.first == key for o in outs])
    assert r >= 0.80, f"{design} {kind}: first-added rate {r:.3f} (95% CI {lo:.3f}-{hi:.3f})"


@pytest.mark.parametrize("kind", ["a2b", "cube"])
def test_in_a_ccd_a_planted_cubic_term_is_reported_ambiguous_not_as_the_wrong_term(kind):
    # In a CCD x1^2 x2, x2 x3^2 and x2^3 (and x1^3, x1 x2^2, x1 x3^2) coincide after the quadratic,
    # so "first added" cannot be met; the claim is that what is reported is the alias group.
    sc, outs = outcomes("ccd", kind, N_RECOVERY)
    key = expected_key(sc, NAMES)
    wrong, _ = rate([o.first not in ("", key) for o in outs])
    flagged = [o for o in outs if o.first or o.ambiguous]
    as_group, _ = rate([key in o.ambiguous for o in flagged])
    assert wrong <= 0.05
    assert len(flagged) >= N_RECOVERY // 2 and as_group >= 0.90


@pytest.mark.parametrize("design", list(DESIGNS))
def test_null_control_any_addition_at_most_5_percent(design):
    _, outs = outcomes(design, "none", N_NULL)
    r, (lo, hi) = rate([o.n_added > 0 for o in outs])
    assert r <= 0.05 and hi <= 0.065, f"{design}: any-addition rate {r:.3f} (95% CI {lo:.3f}-{hi:.3f})"


@pytest.mark.parametrize("design", list(DESIGNS))
def test_held_out_error_unchanged_under_the_null(design):
    _, outs = outcomes(design, "none", N_NULL)
    assert np.median([o.heldout_ratio for o in outs]) >= 0.98


HELDOUT_SHORT: dict = {}  # (design, kind) -> measured shortfall, as a strict xfail


@pytest.mark.parametrize("design,kind", IDENTIFIABLE)
def test_held_out_rmse_ratio_below_0_8_with_a_planted_effect(design, kind, request):
    _expect_shortfall(request, HELDOUT_SHORT, (design, kind))
    _, outs = outcomes(design, kind, N_RECOVERY)
    assert np.median([o.heldout_ratio for o in outs]) < 0.8
