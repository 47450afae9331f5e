"""Seeded data sets with a known planted effect, for the acceptance tests and the benchmark.

Every data set has the design's factor columns, a numeric column ``aux`` (independent normal
draws), a text column ``batch`` (two balanced levels in random order), a run-order column ``run``
(a random permutation, i.e. a randomised run order) and the response ``y``. Nothing is planted
in the extra columns unless the kind says so, so the library always holds the same candidates.

Truth: a full quadratic in the coded factors (intercept ``QUAD_INTERCEPT``, other coefficients
standard normal per data set) plus noise of standard deviation ``SIGMA`` and the planted effect.

SNR is the RMS over the design's runs of the planted effect divided by the noise sd. What counts
as "the planted effect" is ``Scenario.snr_basis``:

- ``"lacking"`` (default): the part of the effect's mean response that the quadratic base model
  cannot represent on this design (its residual after least-squares projection onto the base
  model's columns over the runs). A component inside the base model's span is not missing: the
  base fits it with other coefficients, no method can or should find it, and how large that
  component is depends on the design (84% of a cube's variance on the bao2024 runs, 76% on a
  CCD). On this basis SNR fixes the non-centrality of the lack of fit (n * SNR^2), so "SNR 2"
  means equally detectable on every design and for every kind. The raw column is planted (the
  truth holds the whole cube), scaled so that its lacking part has the target RMS.
- ``"raw"``: the centred planted column itself, part of which the quadratic base absorbs.

``log``: the quadratic is the mean of log(y) and the noise is multiplicative,
log(y) = mu(x) + N(0, s^2). On the ``lacking`` basis the centred mu has RMS ``LOG_AMPLITUDE``
over the runs and s is set so that the part of E[y] (on y's own scale) that a quadratic in y
cannot represent has ``snr`` times the RMS noise sd of y: with R = RMS(lacking part of exp(mu)) /
RMS(exp(mu)), SNR = R / sqrt(exp(s^2) - 1), so s = sqrt(log(1 + (R / snr)^2)). On the ``raw``
basis s = ``LOG_SIGMA`` and the RMS of the centred mu is ``snr * LOG_SIGMA`` (log-scale range over
log-scale noise).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..factors import Factor
from ..terms import model_matrix, model_terms

SIGMA = 1.0
QUAD_INTERCEPT = 30.0
LOG_SIGMA = 0.3       # log-scale noise sd on the "raw" basis
LOG_AMPLITUDE = 1.0   # RMS over the runs of the centred log-mean on the "lacking" basis
SNR_BASES = ("lacking", "raw")
PLANTED_KINDS = ("none", "a2b", "cube", "covariate", "drift", "block", "log")


@dataclass(frozen=True)
class Scenario:
    """A generator: the design (coded), its factors, the planted kind and its strength."""

    x_coded: np.ndarray
    factors: tuple[Factor, ...]
    kind: str
    snr: float
    a2b_term: tuple[int, ...] = (2, 1, 0)
    cube_term: tuple[int, ...] = (3, 0, 0)
    snr_basis: str = "lacking"

    def __post_init__(self):
        if self.snr_basis not in SNR_BASES:
            raise ValueError(f"snr_basis must be one of {', '.join(SNR_BASES)}, got {self.snr_basis!r}")


@dataclass(frozen=True)
class Truth:
    """The per-data-set draws that a fresh replicate from the same generator reuses."""

    beta: np.ndarray
    scale: float
    block_shift_level: str = "b2"


def draw_truth(sc: Scenario, rng: np.random.Generator) -> Truth:
    p = len(model_terms(sc.x_coded.shape[1], "quadratic"))
    beta = np.concatenate([[QUAD_INTERCEPT], rng.standard_normal(p)])
    if sc.kind == "log":
        beta = np.concatenate([[np.log(QUAD_INTERCEPT)], rng.standard_normal(p)])
    return Truth(beta, 1.0)


def planted_column(sc: Scenario, extras: dict) -> np.ndarray:
    x = sc.x_coded
    if sc.kind == "a2b":
        return model_matrix(x, [sc.a2b_term], with_intercept=False)[:, 0]
    if sc.kind == "cube":
        return model_matrix(x, [sc.cube_term], with_intercept=False)[:, 0]
    if sc.kind == "covariate":
        return extras["aux"]
    if sc.kind == "drift":
        return extras["run"].astype(float)
    if sc.kind == "block":
        return (extras["batch"] == "b2").astype(float)
    return np.zeros(len(x))


def lacking_part(x_coded: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``v`` minus its least-squares projection onto the quadratic base model's columns over the
    runs: what the base model cannot represent of ``v`` on this design."""
    X0 = model_matrix(x_coded, model_terms(x_coded.shape[1], "quadratic"))
    coef, *_ = np.linalg.lstsq(X0, v, rcond=None)
    return v - X0 @ coef


def _rms(v: np.ndarray) -> float:
    return float(np.sqrt(np.mean(v**2)))


def log_noise_sd(sc: Scenario, mu: np.ndarray) -> float:
    """The log-scale noise sd s that gives ``sc.snr`` for log-mean ``mu`` (see the module docstring)."""
    if sc.snr_basis == "raw":
        return LOG_SIGMA
    median = np.exp(mu)
    ratio = _rms(lacking_part(sc.x_coded, median)) / _rms(median)
    return float(np.sqrt(np.log1p((ratio / sc.snr) ** 2)))


def make_dataset(sc: Scenario, truth: Truth, rng: np.random.Generator, with_mean: bool = False):
    """One data set from the generator (fresh extras and noise; the truth is held fixed). With
    ``with_mean`` also the noise-free response (the median for ``log``) of each run."""
    n = len(sc.x_coded)
    extras = {"aux": rng.standard_normal(n),
              "batch": np.array(["b1", "b2"] * (n // 2) + ["b1"] * (n % 2))[rng.permutation(n)],
              "run": rng.permutation(n) + 1}
    X0 = model_matrix(sc.x_coded, model_terms(sc.x_coded.shape[1], "quadratic"))
    mu = X0 @ truth.beta
    if sc.kind == "log":
        mu_c = mu - mu.mean()
        amplitude = LOG_AMPLITUDE if sc.snr_basis == "lacking" else sc.snr * LOG_SIGMA
        mu = mu.mean() + mu_c * (amplitude / _rms(mu_c))
        y = np.exp(mu + log_noise_sd(sc, mu) * rng.standard_normal(n))
        mean = np.exp(mu)
    else:
        e = planted_column(sc, extras)
        e = e - e.mean()
        rms = _rms(lacking_part(sc.x_coded, e) if sc.snr_basis == "lacking" else e)
        if sc.kind != "none" and rms < 1e-9 * max(_rms(e), 1e-300):
            raise ValueError(f"the planted {sc.kind} effect lies inside the base model's span on this design")
        if sc.kind != "none" and rms > 0:
            mu = mu + e * (sc.snr * SIGMA / rms)
        y = mu + SIGMA * rng.standard_normal(n)
        mean = mu
    actual = np.column_stack([f.decode(sc.x_coded[:, j]) for j, f in enumerate(sc.factors)])
    df = pd.DataFrame(actual, columns=[f.name for f in sc.factors])
    df["aux"] = extras["aux"]
    df["batch"] = extras["batch"]
    df["run"] = extras["run"]
    df["y"] = y
    return (df, mean) if with_mean else df


def expected_key(sc: Scenario, factor_names) -> str:
    """The candidate key the planted effect should be found as."""
    from ..terms import term_label
    names = list(factor_names)
    return {"a2b": f"term:{term_label(sc.a2b_term, names)}", "cube": f"term:{term_label(sc.cube_term, names)}",
            "covariate": "covariate:aux", "drift": "run_order:run (linear drift)", "block": "block:batch",
            "log": "transform:log"}.get(sc.kind, "")


@dataclass(frozen=True)
class TrialOutcome:
    """What one seeded data set gave: the first effect added (key or ""), the keys of an ambiguous
    group (if the selection stopped on one), how many effects were added, and the RMSE of the base
    and final models on a fresh data set from the same generator (same truth, new noise and extras),
    and the RMSE the true noise-free response would have there (the floor no model can beat)."""

    first: str
    ambiguous: tuple[str, ...]
    n_added: int
    heldout_rmse_before: float
    heldout_rmse_after: float
    heldout_rmse_truth: float

    @property
    def heldout_ratio(self) -> float:
        return self.heldout_rmse_after / self.heldout_rmse_before

    @property
    def heldout_ratio_truth(self) -> float:
        """The ratio the true model would reach: the best any correction can do."""
        return self.heldout_rmse_truth / self.heldout_rmse_before


def trial(sc: Scenario, seed: int, cfg=None) -> TrialOutcome:
    """Generate, diagnose (refit mode, order column ``run``) and score on fresh data."""
    from .core import build_problem, run
    from .select import SelectConfig
    cfg = cfg or SelectConfig()
    rng = np.random.default_rng(seed)
    truth = draw_truth(sc, rng)
    df = make_dataset(sc, truth, rng)
    factors = list(sc.factors)
    prob = build_problem(df, factors, "y", order_column="run")
    diag, corr = run(prob, cfg, with_tests=False)
    fresh_df, fresh_mean = make_dataset(sc, truth, rng, with_mean=True)
    fresh = build_problem(fresh_df, factors, "y", order_column="run")
    before = float(np.sqrt(np.mean((fresh.y - corr.predict("base", fresh)) ** 2)))
    after = float(np.sqrt(np.mean((fresh.y - corr.predict("final", fresh)) ** 2))) if diag.effects else before
    amb = tuple(e.key for e in diag.ambiguous[0]) if diag.ambiguous else ()
    floor = float(np.sqrt(np.mean((fresh.y - fresh_mean) ** 2)))
    return TrialOutcome(diag.effects[0].key if diag.effects else "", amb, len(diag.effects), before, after, floor)


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Exact two-sided binomial confidence interval for k successes in n trials."""
    from scipy import stats
    a = 1 - level
    lo = 0.0 if k == 0 else float(stats.beta.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(stats.beta.ppf(1 - a / 2, k + 1, n - k))
    return lo, hi
