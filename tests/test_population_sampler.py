"""The population sampler: declared distributions are what is drawn, seeds make the apples
reproducible, and Table 1's Red Fuji stalks are what the shipped population draws."""
import dataclasses
import json
import math
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from rsm.errors import RsmInputError
from rsm.population import read_population, sample_apples, summarise_point
from rsm.population.population import draw
from rsm.population.summary import wilson_interval

N = 10_000
RED_FUJI = Path(__file__).resolve().parents[1] / "rsm" / "data" / "bao2024" / "population_red_fuji.toml"
NAMES = ("a", "b", "c", "d", "e", "f", "g")

DECLARED = """
[params.a]
dist = "normal"
mean = 5.0
sd = 2.0
[params.b]
dist = "truncnormal"
mean = 2.7
sd = 0.3
low = 2.4
high = 3.6
[params.c]
dist = "uniform"
low = -1.0
high = 3.0
[params.d]
dist = "lognormal"
mean = 6.2
sd = 2.3
[params.e]
dist = "histogram"
edges = [10.0, 15.0, 25.0, 30.0]
weights = [0.3, 0.5, 0.2]
[params.f]
dist = "fixed"
value = 1.25
[params.g]
dist = "scaled"
of = "d"
factor = 0.5
"""

FROZEN = {
    "a": stats.norm(5.0, 2.0),
    "b": stats.truncnorm((2.4 - 2.7) / 0.3, (3.6 - 2.7) / 0.3, loc=2.7, scale=0.3),
    "c": stats.uniform(-1.0, 4.0),
    "d": stats.lognorm(math.sqrt(math.log1p((2.3 / 6.2) ** 2)),
                       scale=math.exp(math.log(6.2) - 0.5 * math.log1p((2.3 / 6.2) ** 2))),
}


def _population(tmp_path, text=DECLARED, known=NAMES):
    path = tmp_path / "pop.toml"
    path.write_text(text)
    return read_population(path, known)


@pytest.mark.parametrize("name", ["a", "b", "c", "d"])
def test_declared_distribution_is_reproduced_within_sampling_error_over_10000_draws(tmp_path, name):
    x = draw(_population(tmp_path), seed=7, row=0, n=N)[name]
    ref = FROZEN[name]
    se = ref.std() / math.sqrt(N)
    assert abs(x.mean() - ref.mean()) < 4 * se
    assert abs(x.std() / ref.std() - 1) < 4 * math.sqrt(max(ref.stats(moments="k") + 2, 0.5) / (4 * N))
    assert stats.kstest(x, ref.cdf).pvalue > 1e-3


def test_a_histogram_draws_its_class_shares_uniformly_within_each_class(tmp_path):
    x = draw(_population(tmp_path), seed=7, row=0, n=N)["e"]
    counts = np.histogram(x, [10, 15, 25, 30])[0]
    for share, count in zip([0.3, 0.5, 0.2], counts):
        assert abs(count / N - share) < 4 * math.sqrt(share * (1 - share) / N)
    inner = x[(x >= 15) & (x < 25)]
    assert stats.kstest(inner, stats.uniform(15, 10).cdf).pvalue > 1e-3


def test_histogram_weights_whose_sum_overflows_draw_as_their_ratios_without_a_warning(tmp_path, recwarn):
    huge = _population(tmp_path, "[params.e]\ndist = 'histogram'\nedges = [1, 2, 3]\nweights = [1e308, 1e308]\n")
    even = _population(tmp_path, "[params.e]\ndist = 'histogram'\nedges = [1, 2, 3]\nweights = [1, 1]\n")
    assert np.array_equal(draw(huge, seed=7, row=0, n=200)["e"], draw(even, seed=7, row=0, n=200)["e"])
    assert dict(huge.params)["e"].mean == pytest.approx(2.0)
    far = _population(tmp_path, "[params.e]\ndist = 'histogram'\nedges = [1e300, 1.5e300, 2e300]\nweights = [1, 1]\n")
    assert dict(far.params)["e"].mean == pytest.approx(1.5e300)
    assert dict(far.params)["e"].sd == pytest.approx(1e300 / math.sqrt(12))
    assert not recwarn.list


def test_fixed_is_constant_and_scaled_follows_its_parameter(tmp_path):
    d = draw(_population(tmp_path), seed=7, row=0, n=100)
    assert np.all(d["f"] == 1.25)
    assert np.array_equal(d["g"], 0.5 * d["d"])


def test_same_seed_same_apples_other_seed_or_row_other_apples(tmp_path):
    pop = _population(tmp_path)
    assert sample_apples(pop, 3, 2, 50) == sample_apples(pop, 3, 2, 50)
    assert sample_apples(pop, 4, 2, 50) != sample_apples(pop, 3, 2, 50)
    assert sample_apples(pop, 3, 1, 50) != sample_apples(pop, 3, 2, 50)


def test_a_larger_sample_keeps_the_first_apples(tmp_path):
    pop = _population(tmp_path)
    assert sample_apples(pop, 3, 0, 200)[:50] == sample_apples(pop, 3, 0, 50)


def test_a_parameter_draws_the_same_whatever_else_is_declared(tmp_path):
    only_a = _population(tmp_path, "[params.a]\ndist = 'normal'\nmean = 5.0\nsd = 2.0\n")
    assert np.array_equal(draw(only_a, 3, 0, 20)["a"], draw(_population(tmp_path), 3, 0, 20)["a"])


@pytest.mark.parametrize("text, message", [
    ("[params.a]\ndist = 'weibull'\nmean = 1\n", "unknown distribution 'weibull'"),
    ("[params.a]\ndist = 'normal'\nmean = 1\nsd = -0.5\n", "sd = -0.5 must be positive"),
    ("[params.a]\ndist = 'lognormal'\nmean = 1\nsd = -1\n", "sd = -1 must be positive"),
    ("[params.zz]\ndist = 'normal'\nmean = 1\nsd = 1\n", "no parameter 'zz'"),
    ("[params.a]\ndist = 'uniform'\nlow = 2\nhigh = 1\n", "must be below"),
    ("[params.a]\ndist = 'truncnormal'\nmean = 0\nsd = 1\nlow = 7.5\nhigh = 8\n", "almost none of the normal's mass"),
    ("[params.a]\ndist = 'truncnormal'\nmean = 0\nsd = 1\nlow = -40\nhigh = -39\n", "almost none of the normal's mass"),
    ("[params.a]\ndist = 'normal'\nmean = 1\n", "needs sd"),
    ("[params.a]\ndist = 'normal'\nmean = 1\nsd = 1\nsigma = 2\n", "not 'sigma'"),
    ("[params.a]\ndist = 'scaled'\nof = 'b'\nfactor = 2\n", "does not draw"),
    ("[params.a]\ndist = 'histogram'\nedges = [1, 2]\nweights = [0.5, 0.5]\n", "need 1 weights"),
    ("[popluation]\nname = 'x'\n", "unknown table"),
    ("[params.a]\ndist = ['normal']\nmean = 1\nsd = 1\n", r"unknown distribution \['normal'\]"),
    ("[params.a]\ndist = 'fixed'\nvalue = 1" + "0" * 400 + "\n", r"value = 1000000000\d*\.\.\. \(401 characters\) is not a finite number"),
    ("[params.a]\ndist = 'histogram'\nedges = [1, 1" + "0" * 400 + "]\nweights = [1]\n",
     "edges must be a list of finite numbers"),
    ("[params.a]\ndist = 'histogram'\nedges = [-1e308, 1e308]\nweights = [1]\n", "wider than a float holds"),
    ("[params.a]\ndist = {normal = 1}\nmean = 1\nsd = 1\n", "unknown distribution {'normal': 1}"),
])
def test_bad_population_is_a_one_line_error(tmp_path, text, message):
    with pytest.raises(RsmInputError, match=message) as err:
        _population(tmp_path, text)
    assert "\n" not in str(err.value)


def test_the_red_fuji_population_draws_table_1_stalks():
    from solver import load_params

    pop = read_population(RED_FUJI, dataclasses.asdict(load_params()))
    d = draw(pop, seed=0, row=0, n=N)
    length = d["stalk_length_mm"]
    assert (length.min(), length.max()) >= (10.1, 0) and length.max() <= 30.4
    for share, observed in ((0.29, (length < 15).mean()), (0.20, (length > 25).mean())):
        assert abs(observed - share) < 4 * math.sqrt(share * (1 - share) / N)   # Figure 3's shares
    # Table 1's mean is 19.3; the three-class histogram's own mean is 19.38 (a stated difference)
    assert abs(length.mean() - 19.38) < 4 * length.std() / math.sqrt(N)
    assert abs(d["stalk_diameter_mm"].mean() - 2.7) < 0.01 and abs(d["stalk_diameter_mm"].std() - 0.3) < 0.015
    assert abs(d["branch_diameter_mm"].mean() - 6.2) < 4 * 2.3 / math.sqrt(N)
    assert np.array_equal(d["joint_offset_mm"], 0.5 * d["branch_diameter_mm"])
    axial = d["fruit_axial_diameter_mm"]
    assert 59.6 <= axial.min() and axial.max() <= 92.8 and abs(axial.mean() - 72.3) < 4 * 6.64 / math.sqrt(N)
    mass = d["fruit_mass_kg"]
    assert 0.1752 <= mass.min() and mass.max() <= 0.3891 and abs(mass.mean() - 0.2876) < 4 * 0.0428 / math.sqrt(N)


RED_FUJI_STRENGTHS = RED_FUJI.with_name("population_red_fuji_strengths.toml")


@pytest.mark.parametrize("alpha, beta", [(-2, 2), (-1, 30), (-30, 1), (3, 8), (-8, -3), (5, 6), (-0.1, 0.1)])
def test_truncated_normal_draws_invert_its_cdf_far_into_either_tail(alpha, beta):
    from rsm.population.distributions.truncnormal import standard_ppf

    u = np.concatenate([np.linspace(1e-12, 1 - 1e-12, 2001), [1e-9, 1 - 1e-9, 0.5]])
    z = standard_ppf(u, alpha, beta)
    assert np.all((alpha <= z) & (z <= beta)) and np.all(np.diff(z[:2001]) >= 0)
    # the quantile to within 8 units in the last place of max(|z|, 1): the residual of each
    # tail's probability over the density (scipy's own ppf is 5e9 units off at (-1, 30), u = 1 - 1e-12)
    tail_error = np.where(u < 0.5, stats.truncnorm.cdf(z, alpha, beta) - u, (1 - u) - stats.truncnorm.sf(z, alpha, beta))
    z_error = tail_error / stats.truncnorm.pdf(z, alpha, beta)
    assert np.max(np.abs(z_error) / np.spacing(np.maximum(np.abs(z), 1))) < 8


_DRAW_SCRIPT = """
import dataclasses, json, sys
from rsm.population import read_population
from rsm.population.population import draw
from solver import load_params
known = dataclasses.asdict(load_params())
out = [{k: v.tolist() for k, v in draw(read_population(path, known), seed=5, row=2, n=300).items()}
       for path in sys.argv[1:]]
print(json.dumps(out))
"""


@pytest.mark.skipif(platform.machine().lower() not in ("x86_64", "amd64"), reason="numpy's x86-64 dispatch")
def test_a_seed_draws_the_same_apples_without_numpys_simd_kernels():
    """numpy's AVX-512 exp/log differ from the C library's; a Python restricted to numpy's baseline
    kernels stands in for a CPU without them (see tests/test_solver_machine_independence.py)."""
    from conftest import numpy_baseline_env
    from solver import load_params

    env = numpy_baseline_env()
    paths = [str(RED_FUJI), str(RED_FUJI_STRENGTHS)]
    proc = subprocess.run([sys.executable, "-c", _DRAW_SCRIPT, *paths], env=env, capture_output=True,
                          text=True, timeout=120, check=True)
    other = json.loads(proc.stdout.strip().splitlines()[-1])
    known = dataclasses.asdict(load_params())
    here = [{k: v.tolist() for k, v in draw(read_population(Path(p), known), seed=5, row=2, n=300).items()}
            for p in paths]
    assert other == here and all(len(d) >= 6 for d in here)


def test_the_apples_are_drawn_without_numpys_transcendental_ufuncs(monkeypatch):
    """numpy's float64 exp/log differ in the last bit between CPUs with and without AVX-512;
    the draws use only the C library (math, scipy.special), so a seed gives the same apples on both."""
    from solver import load_params

    pops = [read_population(path, dataclasses.asdict(load_params())) for path in (RED_FUJI, RED_FUJI_STRENGTHS)]
    before = [draw(pop, seed=3, row=1, n=500) for pop in pops]

    def refused(*args, **kwargs):
        raise AssertionError("a numpy transcendental ufunc was called while drawing apples")

    for name in ("exp", "expm1", "exp2", "log", "log1p", "log2", "log10", "logaddexp", "power", "sqrt"):
        monkeypatch.setattr(np, name, refused)
    after = [draw(pop, seed=3, row=1, n=500) for pop in pops]
    monkeypatch.undo()
    for b, a in zip(before, after):
        assert b.keys() == a.keys() and all(np.array_equal(b[k], a[k]) for k in b)
        assert len(b) >= 6




def test_a_population_that_extends_another_adds_to_its_draws_and_keeps_its_apples():
    from solver import load_params

    known = dataclasses.asdict(load_params())
    base, variant = read_population(RED_FUJI, known), read_population(RED_FUJI_STRENGTHS, known)
    assert variant.names[:len(base.names)] == base.names
    added = set(variant.names) - set(base.names)
    assert added == {"stalk_failure_stress_MPa", "stalk_yield_stress_MPa", "layer_normal_strength_MPa",
                     "layer_shear_strength_MPa"}
    b, v = draw(base, seed=3, row=2, n=N), draw(variant, seed=3, row=2, n=N)
    for name in base.names:                      # the same apples: each parameter has its own stream
        assert np.array_equal(b[name], v[name])
    for name, mean in (("stalk_failure_stress_MPa", 5.56), ("layer_normal_strength_MPa", 4.283)):
        x = v[name]
        assert abs(x.mean() - mean) < 4 * 0.068 * mean / math.sqrt(N)
        assert abs(x.std() / x.mean() - 0.068) < 0.004
    assert np.allclose(v["stalk_yield_stress_MPa"] / v["stalk_failure_stress_MPa"], 3.14 / 5.56, rtol=1e-5)
    assert np.allclose(v["layer_shear_strength_MPa"] / v["layer_normal_strength_MPa"], 2.976 / 4.283, rtol=1e-5)


def test_a_variant_replaces_the_base_parameter_of_the_same_name(tmp_path):
    (tmp_path / "base.toml").write_text(DECLARED)
    pop = _population(tmp_path, '[population]\nextends = "base.toml"\n[params.f]\ndist = "fixed"\nvalue = 2.5\n')
    assert set(pop.names) == set(NAMES)
    assert np.all(draw(pop, seed=0, row=0, n=5)["f"] == 2.5)


def test_an_unknown_population_key_or_top_level_value_is_refused_naming_the_known_ones(tmp_path):
    (tmp_path / "base.toml").write_text(DECLARED)
    with pytest.raises(RsmInputError, match=r"\[population\] has no key 'extend' \(known: name, source, note, "
                                            r"extends\)"):
        _population(tmp_path, '[population]\nextend = "base.toml"\n[params.f]\ndist = "fixed"\nvalue = 2.5\n')
    with pytest.raises(RsmInputError, match="population must be a \\[population\\] table, not 5"):
        _population(tmp_path, 'population = 5\n[params.f]\ndist = "fixed"\nvalue = 2.5\n')
    with pytest.raises(RsmInputError, match="unknown table 'name'"):
        _population(tmp_path, 'name = "x"\n[params.f]\ndist = "fixed"\nvalue = 2.5\n')


@pytest.mark.parametrize("text, message", [
    ('[population]\nextends = "missing.toml"\n', "missing.toml does not exist"),
    ('[population]\nextends = "pop.toml"\n', "extends loops"),
    ('[population]\nextends = 3\n', "extends must be the path"),
])
def test_a_bad_extends_is_a_one_line_error(tmp_path, text, message):
    with pytest.raises(RsmInputError, match=message) as err:
        _population(tmp_path, text)
    assert "\n" not in str(err.value)

def _wilson(k, n, z=1.959963984540054):
    # the formula itself (Wilson 1927), independent of statsmodels
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return centre - half, centre + half


@pytest.mark.parametrize("k, n", [(18, 20), (20, 20), (0, 5), (94, 100)])
def test_the_retention_interval_is_wilsons(k, n):
    assert wilson_interval(k, n) == pytest.approx(_wilson(k, n), abs=1e-12)


def test_retention_is_the_share_of_picked_apples_whose_stalk_stayed():
    rows = ([{"status": "ok", "outcome": "detached", "force_N": 10.0, "time_s": 1.0}] * 6
            + [{"status": "ok", "outcome": "stalk_broken", "force_N": 20.0, "time_s": 0.5}] * 2
            + [{"status": "no_separation", "outcome": "no_separation", "force_N": None, "time_s": None}]
            + [{"status": "failed", "outcome": "", "force_N": None, "time_s": None}])
    s = summarise_point(rows)
    assert (s["n_apples"], s["n_picked"], s["retention_rate"]) == (10, 8, 0.75)
    assert (s["retention_low95"], s["retention_high95"]) == pytest.approx(_wilson(6, 8))
    assert (s["share_detached"], s["share_stalk_broken"], s["share_no_separation"], s["share_failed"]) == \
        (0.6, 0.2, 0.1, 0.1)
    assert s["force_N_mean"] == pytest.approx(12.5) and s["time_s_q50"] == pytest.approx(1.0)


def test_a_distribution_kind_without_make_is_refused_naming_its_file_not_skipped(tmp_path, monkeypatch):
    """A kind module lacking make(spec, where) used to be skipped, so its dist was 'unknown distribution'."""
    from rsm.errors import ExtensionError
    from rsm.population import distributions

    folder = tmp_path / "more_kinds"
    folder.mkdir()
    (folder / "half_kind.py").write_text('NAME = "half"\nFIELDS = ("mean",)\n')
    monkeypatch.setattr(distributions, "__path__", list(distributions.__path__) + [str(folder)])
    try:
        with pytest.raises(ExtensionError) as err:
            distributions._modules()
    finally:
        sys.modules.pop("rsm.population.distributions.half_kind", None)
    assert str(err.value) == f"distribution kind {folder / 'half_kind.py'} defines no make(spec, where) -> Distribution"
    monkeypatch.undo()
    assert sorted(distributions._modules()) == sorted(distributions.KINDS)
