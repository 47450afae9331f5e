"""retention_rate from a population summary is fitted on the logit scale and optimised on the
rate scale (rsm.fit.logit)."""
import json

import numpy as np
import pytest

from rsm.cli import main
from rsm.fit.logit import empirical_logit, inverse_logit
from rsm.fit.model import load_models

TRUE = (1.0, 0.8, -0.5)   # logit p = b0 + b1 a + b2 b, in coded units (a, b in [-1, 1])


def _summary(tmp_path, n=400, seed=5):
    rng = np.random.default_rng(seed)
    rows = []
    for a in (-1, 0, 1):
        for b in (-1, 0, 1):
            for _ in range(2):
                p = inverse_logit(TRUE[0] + TRUE[1] * a + TRUE[2] * b)
                k = rng.binomial(n, p)
                rows.append((10 * a + 50, 2 * b + 5, n, k / n))
    path = tmp_path / "retention.csv"
    path.write_text("angle_deg,pull_mm_s,n_picked,retention_rate\n" + "".join(",".join(map(str, r)) + "\n" for r in rows))
    return path


def test_the_empirical_logit_stays_finite_at_0_and_100_percent():
    z = empirical_logit([0.0, 0.5, 1.0], [200, 200, 200])
    assert np.all(np.isfinite(z)) and z[1] == 0.0 and z[0] == pytest.approx(-z[2])
    assert inverse_logit(np.array([-800.0, 0.0, 800.0])).tolist() == [0.0, 0.5, 1.0]


def test_the_logit_and_its_inverse_use_the_c_library_not_numpys_simd_kernels(monkeypatch):
    """numpy's float64 log/tanh/exp differ in the last bit between CPUs (numpy issue #23523); through
    the C library a retention fit and its optimum are the same on every machine."""
    rates, n = np.linspace(0.0, 1.0, 41), np.full(41, 200.0)
    z = np.linspace(-30.0, 30.0, 61)
    before = empirical_logit(rates, n), inverse_logit(z)

    def refused(*args, **kwargs):
        raise AssertionError("a numpy transcendental ufunc was called")

    for name in ("exp", "expm1", "log", "log1p", "tanh", "power"):
        monkeypatch.setattr(np, name, refused)
    after = empirical_logit(rates, n), inverse_logit(z)
    monkeypatch.undo()
    assert all(np.array_equal(b, a) for b, a in zip(before, after))
    k = rates * n
    assert after[0] == pytest.approx(np.log((k + 0.5) / (n - k + 0.5)), rel=1e-15, abs=1e-15)
    assert after[1] == pytest.approx(1.0 / (1.0 + np.exp(-z)), rel=1e-15)


def test_retention_is_fitted_on_the_logit_scale_and_recovers_a_known_logit_surface(tmp_path, capsys):
    data = _summary(tmp_path)
    fit = tmp_path / "fit.json"
    assert main(["fit", str(data), "--factors", "angle_deg,pull_mm_s", "--response", "retention_rate",
                 "--model", "linear", "--range", "angle_deg=40:60", "--range", "pull_mm_s=3:7",
                 "--json", str(fit), "-q"]) == 0
    assert "empirical logit" in capsys.readouterr().err
    d = json.loads(fit.read_text())["responses"]["retention_rate"]
    assert d["scale"] == "logit" and d["model"]["scale"] == "logit"
    assert d["equation"]["coded"].startswith("logit(retention_rate) = ")
    coef = np.array(d["model"]["coef_coded"])
    se = np.sqrt(np.diag(d["model"]["cov_coded"]))
    assert np.all(np.abs(coef - TRUE) < 4 * se), (coef, se)
    model = load_models(fit)["retention_rate"]
    p = model.predict([[60.0, 3.0], [40.0, 7.0]])
    assert p == pytest.approx(inverse_logit(np.array([TRUE[0] + TRUE[1] - TRUE[2], TRUE[0] - TRUE[1] + TRUE[2]])),
                              abs=0.03)
    iv = model.predict_intervals([[50.0, 5.0]])
    assert 0 < iv.pi_low[0] < iv.ci_low[0] < iv.mean[0] < iv.ci_high[0] < iv.pi_high[0] < 1


def test_the_optimiser_sees_the_rate_and_its_gradient(tmp_path):
    from rsm.optimise.evaluate import Evaluator
    from rsm.optimise.problem import GoalSpec, build_optimisation_problem

    data = _summary(tmp_path)
    fit = tmp_path / "fit.json"
    main(["fit", str(data), "--factors", "angle_deg,pull_mm_s", "--response", "retention_rate", "--model", "linear",
          "--json", str(fit), "-q"])
    models = load_models(fit)
    problem = build_optimisation_problem(models, [GoalSpec("retention_rate", "maximize", 0.5, 1.0)])
    ev = Evaluator(problem)
    z = np.array([0.3, -0.4])
    assert ev.responses(z[None, :])[0, 0] == pytest.approx(models["retention_rate"].predict(ev.decode(z))[0])
    v, jac = ev.values_jac(z)
    h = 1e-6
    fd = [(ev.values(z + h * e)[0, 0] - ev.values(z - h * e)[0, 0]) / (2 * h) for e in np.eye(2)]
    assert jac[0] == pytest.approx(fd, rel=1e-5)
    assert main(["optimise", str(fit), "--goal", "retention_rate=max:0.5:1", "--no-plot", "-q",
                 "--json", str(tmp_path / "opt.json")]) == 0
    best = json.loads((tmp_path / "opt.json").read_text())["solutions"][0]
    assert best["factors"]["angle_deg"] == pytest.approx(60.0) and best["factors"]["pull_mm_s"] == pytest.approx(3.0)
    assert 0.5 < best["responses"]["retention_rate"]["mean"] < 1
