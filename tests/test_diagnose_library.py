"""The candidate library, Holm adjustment and aliasing checks of rsm diagnose."""
import numpy as np
import pandas as pd
import pytest
from pydoe import ccdesign
from statsmodels.stats.multitest import multipletests

from rsm.diagnose import build_diagnosis_problem, run
from rsm.diagnose.attribute import holm
from rsm.diagnose.select import SelectConfig
from rsm.diagnose.simulate import Scenario, draw_truth, make_dataset
from rsm.factors import Factor

CODED = (Factor("x1", -1, 1), Factor("x2", -1, 1), Factor("x3", -1, 1))


def _frame(x, y, **extra):
    df = pd.DataFrame(x, columns=["x1", "x2", "x3"])
    for k, v in extra.items():
        df[k] = v
    df["y"] = y
    return df


def test_holm_matches_statsmodels_holm():
    rng = np.random.default_rng(3)
    p = rng.uniform(0, 0.2, 17)
    assert np.array_equal(holm(p), multipletests(p, method="holm")[1])
    tied = np.array([0.01, 0.04, 0.01, 0.3, 0.04, 0.9])   # ties, and values the adjustment caps at 1
    assert np.array_equal(holm(tied), multipletests(tied, method="holm")[1])
    with_nan = np.array([0.02, np.nan, 0.01, 0.5])       # NaN (an untestable candidate) is not in the family
    expected = multipletests(with_nan[[0, 2, 3]], method="holm")[1]
    assert np.isnan(holm(with_nan)[1]) and np.array_equal(holm(with_nan)[[0, 2, 3]], expected)


def test_library_does_not_depend_on_the_response():
    x = ccdesign(3)
    rng = np.random.default_rng(0)
    a = build_diagnosis_problem(_frame(x, rng.normal(50, 1, len(x)), aux=rng.normal(size=len(x))), list(CODED), "y")
    b = build_diagnosis_problem(_frame(x, rng.normal(50, 9, len(x)), aux=a.extra["aux"]), list(CODED), "y")
    assert [c.key for c in a.candidates] == [c.key for c in b.candidates]


def test_library_holds_every_kind_the_issue_lists():
    x = ccdesign(3)
    n = len(x)
    df = _frame(x, np.linspace(10, 20, n), aux=np.arange(n) % 5, batch=["p", "q"] * (n // 2), run=np.arange(1, n + 1))
    prob = build_diagnosis_problem(df, list(CODED), "y", order_column="run")
    kinds = {c.kind for c in prob.candidates}
    assert kinds == {"term", "covariate", "block", "run_order", "transform"}
    keys = {c.key for c in prob.candidates}
    assert {"term:x1:x2:x3", "term:x1^2:x2", "term:x1^3", "covariate:aux", "block:batch",
            "run_order:run (linear drift)", "run_order:run (quadratic drift)", "transform:log",
            "transform:sqrt", "transform:inverse", "transform:inverse_sqrt"} <= keys
    assert "covariate:run" not in keys  # the order column is not also a covariate


def test_excluded_columns_are_not_candidates():
    x = ccdesign(3)
    df = _frame(x, np.linspace(10, 20, len(x)), other_response=np.arange(len(x)))
    prob = build_diagnosis_problem(df, list(CODED), "y", exclude=["other_response"])
    assert not any(c.column == "other_response" for c in prob.candidates)


def test_identifier_and_constant_columns_are_skipped_with_a_reason():
    x = ccdesign(3)
    n = len(x)
    df = _frame(x, np.linspace(10, 20, n), run_key=[f"k{i}" for i in range(n)], status=["ok"] * n)
    prob = build_diagnosis_problem(df, list(CODED), "y")
    reasons = {c.key: c.skip_reason for c in prob.candidates}
    assert "identifier" in reasons["block:run_key"]
    assert "single level" in reasons["block:status"]
    diag, _ = run(prob, SelectConfig())
    skipped = {s.label: s.reason for s in diag.skipped}
    assert "run_key" in skipped and "status" in skipped


def test_cube_is_not_estimable_in_a_face_centred_ccd():
    x = ccdesign(3, face="ccf")
    prob = build_diagnosis_problem(_frame(x, np.random.default_rng(1).normal(50, 1, len(x))), list(CODED), "y")
    diag, _ = run(prob, SelectConfig())
    skipped = {s.label: s.reason for s in diag.skipped}
    assert "not estimable" in skipped["x1^3"]


def test_transforms_are_skipped_when_the_response_is_not_positive():
    x = ccdesign(3)
    y = np.random.default_rng(2).normal(0, 1, len(x))
    diag, _ = run(build_diagnosis_problem(_frame(x, y), list(CODED), "y"), SelectConfig())
    skipped = {s.label: s.reason for s in diag.skipped}
    assert "<= 0" in skipped["log (Box-Cox lambda 0)"]


@pytest.mark.parametrize("seed", range(5))
def test_a2b_planted_in_a_face_centred_ccd_is_reported_ambiguous_not_as_the_wrong_term(seed):
    # In a face-centred CCD, x1^2 x2 and x2 x3^2 coincide on every run (after the quadratic).
    sc = Scenario(ccdesign(3, face="ccf"), CODED, "a2b", 6.0)
    rng = np.random.default_rng(seed)
    df = make_dataset(sc, draw_truth(sc, rng), rng)
    diag, _ = run(build_diagnosis_problem(df, list(CODED), "y", order_column="run"), SelectConfig())
    assert diag.effects == ()
    group = {e.label for e in diag.ambiguous[0]}
    assert {"x1^2:x2", "x2:x3^2"} <= group
    assert "indistinguishable" in diag.ambiguous[0][0].note


def test_a_strong_planted_covariate_is_added_with_a_confidence_interval_covering_it():
    x = ccdesign(3)
    n = len(x)
    rng = np.random.default_rng(11)
    aux = rng.normal(size=n)
    y = 40 + 2 * x[:, 0] - x[:, 1] ** 2 + 3.0 * aux + rng.normal(0, 0.5, n)
    diag, _ = run(build_diagnosis_problem(_frame(x, y, aux=aux), list(CODED), "y"), SelectConfig())
    assert [e.key for e in diag.effects] == ["covariate:aux"]
    c = diag.effects[0].coefficients[0]
    assert c.ci_low < 3.0 < c.ci_high
    assert diag.error_after.cv_rmse < diag.error_before.cv_rmse


def test_same_seed_gives_the_same_diagnosis():
    sc = Scenario(ccdesign(3), CODED, "block", 2.0)
    rng = np.random.default_rng(5)
    df = make_dataset(sc, draw_truth(sc, rng), rng)
    a = run(build_diagnosis_problem(df, list(CODED), "y", order_column="run"), SelectConfig(seed=4))[0].to_dict()
    b = run(build_diagnosis_problem(df, list(CODED), "y", order_column="run"), SelectConfig(seed=4))[0].to_dict()
    assert a == b


@pytest.mark.parametrize("kind", ["cube", "a2b", "covariate", "block"])
def test_the_generator_plants_the_lacking_part_of_an_effect_at_the_asked_snr(kind):
    # SNR ("lacking" basis) = RMS over the runs of what the quadratic cannot represent of the
    # noise-free response / noise sd; the quadratic truth itself lies wholly in the base model.
    from rsm.diagnose.simulate import SIGMA, lacking_part

    sc = Scenario(ccdesign(3), CODED, kind, 2.5)
    rng = np.random.default_rng(3)
    _, mean = make_dataset(sc, draw_truth(sc, rng), rng, with_mean=True)
    lacking = lacking_part(sc.x_coded, mean)
    assert np.sqrt(np.mean(lacking**2)) / SIGMA == pytest.approx(2.5, rel=1e-9)


def test_the_log_generator_sets_the_noise_so_the_lacking_part_of_e_y_has_the_asked_snr():
    from rsm.diagnose.simulate import LOG_SIGMA, lacking_part, log_noise_sd

    sc = Scenario(ccdesign(3), CODED, "log", 2.0)
    rng = np.random.default_rng(4)
    _, median = make_dataset(sc, draw_truth(sc, rng), rng, with_mean=True)
    s = log_noise_sd(sc, np.log(median))
    mean_y = median * np.exp(s**2 / 2)                       # lognormal mean
    sd_y = mean_y * np.sqrt(np.expm1(s**2))                  # lognormal sd, run by run
    snr = np.sqrt(np.mean(lacking_part(sc.x_coded, mean_y) ** 2)) / np.sqrt(np.mean(sd_y**2))
    assert snr == pytest.approx(2.0, rel=1e-9)
    # and on the raw basis the log-scale noise is the fixed LOG_SIGMA
    assert log_noise_sd(Scenario(ccdesign(3), CODED, "log", 2.0, snr_basis="raw"), np.log(median)) == LOG_SIGMA


def test_a_folds_poll_names_its_best_candidate_where_the_full_selection_stops_ambiguous():
    # two copies of one covariate cannot be told apart: the selection stops on them, but a
    # cross-validation fold polled for its attribution names the one it would add
    from rsm.diagnose.attribute import CandidatePack
    from rsm.diagnose.candidates import Candidate
    from rsm.diagnose.select import select_path
    rng = np.random.default_rng(4)
    n = 30
    x, c = rng.uniform(-1, 1, n), rng.standard_normal(n)
    y = 1.0 + x + 3.0 * c + rng.standard_normal(n)
    X0 = np.column_stack([np.ones(n), x])
    cands = [Candidate("covariate", name, f"covariate:{name}", c[:, None], (name,), column=name) for name in ("c", "c_copy")]
    pack = CandidatePack.build(cands)
    stopped = select_path(y, np.zeros(n), X0, pack, SelectConfig(max_effects=1), False)
    polled = select_path(y, np.zeros(n), X0, pack, SelectConfig(max_effects=1), False, poll=True)
    assert not stopped.steps and set(stopped.ambiguous) == {0, 1}
    assert len(polled.steps) == 1 and polled.steps[0].index in (0, 1)


# --- the library is a registry: a new kind is one new file (rsm.registry.discover) ---

LOG_FACTOR_KIND = '''
"""A factor on a log scale: ln((x + 1.25) / 1.25) of each coded factor (the registry test's kind)."""
import numpy as np

from rsm.diagnose.candidates import Candidate

KIND = "log_factor"
ORDER = 60


def enumerate_candidates(ctx):
    return [Candidate(KIND, f"ln({name})", f"log_factor:{name}", column_names=(f"ln({name})",),
                      columns=np.log((ctx.x_coded[:, j] + 1.25) / 1.25)[:, None])
            for j, name in enumerate(ctx.factor_names)]
'''


@pytest.fixture()
def more_kinds(tmp_path, monkeypatch):
    """A folder appended to the candidate package's search path (its modules are cleaned up after)."""
    import sys

    import rsm.diagnose.candidates as candidates

    folder = tmp_path / "more_kinds"
    folder.mkdir()
    monkeypatch.setattr(candidates, "__path__", list(candidates.__path__) + [str(folder)])
    yield folder
    for name in [m for m in sys.modules if m.startswith("rsm.diagnose.candidates.") and "kind" in m]:
        sys.modules.pop(name)


def test_a_candidate_kind_in_one_new_file_is_found_in_its_order_and_added_by_the_diagnosis(more_kinds, monkeypatch):
    import rsm.diagnose.candidates as candidates

    (more_kinds / "log_factor_kind.py").write_text(LOG_FACTOR_KIND)
    registry = candidates._registry()
    assert tuple(registry) == ("term", "covariate", "block", "run_order", "transform", "log_factor")
    monkeypatch.setattr(candidates, "REGISTRY", registry)
    monkeypatch.setattr(candidates, "KINDS", tuple(registry))
    rng = np.random.default_rng(1)
    a, b = (np.tile(v.ravel(), 2) for v in np.meshgrid(np.linspace(-1, 1, 5), np.linspace(-1, 1, 5)))
    y = 10 * np.log((a + 1.25) / 1.25) + 2 * b + rng.normal(0, 0.05, len(a))
    data = pd.DataFrame({"x1": a, "x2": b, "y": y})
    diagnosis, _ = run(build_diagnosis_problem(data, list(CODED[:2]), "y"))
    assert [(e.kind, e.label) for e in diagnosis.effects] == [("log_factor", "ln(x1)")]


def test_a_candidate_kind_without_its_order_is_refused_in_one_line_naming_its_file(more_kinds):
    import rsm.diagnose.candidates as candidates
    from rsm.errors import ExtensionError

    (more_kinds / "unordered_kind.py").write_text(LOG_FACTOR_KIND.replace("ORDER = 60\n", ""))
    with pytest.raises(ExtensionError, match=r"^candidate kind .*more_kinds/unordered_kind\.py defines no ORDER"):
        candidates._registry()
    (more_kinds / "unordered_kind.py").unlink()
    (more_kinds / "twin_kind.py").write_text(LOG_FACTOR_KIND.replace('"log_factor"', '"term"'))
    with pytest.raises(ExtensionError, match=r"twin_kind\.py has the KIND 'term' of rsm/diagnose/candidates/terms\.py"):
        candidates._registry()


def test_a_kind_declares_itself_outside_the_factor_space_so_a_new_one_is_one_file():
    from rsm.diagnose import candidates

    assert candidates.OUTSIDE_KINDS == ("covariate", "block", "run_order")
    assert all(getattr(candidates.REGISTRY[k], "OUTSIDE_FACTOR_SPACE", False) is True for k in candidates.OUTSIDE_KINDS)
    assert not any(getattr(candidates.REGISTRY[k], "OUTSIDE_FACTOR_SPACE", False) for k in ("term", "transform"))
