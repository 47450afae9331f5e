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

Three options serve the detection gate's acceptance (issue 15); each draws from the seed's stream
only when set, so the data sets of the other scenarios are unchanged:

- ``blocks``: the design's runs carry these block labels (``blocked_design`` splits CCDs and
  Box-Behnken designs, centre points included, across 2-4 blocks). The rows are then in run
  order (the blocks one after another, runs randomised within each), the text column ``block``
  names each run's block and ``run`` numbers the rows 1..n, so it correlates with the block.
  Kind ``block`` shifts one block, chosen at random (scaled to the SNR). (Random shifts of every
  block would often be nearly linear in block order, and so in run order: a drift and a block
  shift are then honestly indistinguishable.)
- ``aux_corr``: a harmless covariate ``aux2`` whose sample correlation with ``aux`` is exactly
  this value (kind ``covariate`` plants on ``aux``).
- ``outlier_sd`` (lo, hi): one run, chosen at random, is shifted by a uniform draw in
  [lo, hi] noise sd with a random sign (not in the fresh, held-out replicate).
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
    blocks: tuple[str, ...] | None = None
    aux_corr: float = 0.0
    outlier_sd: tuple[float, float] | None = None

    def __post_init__(self):
        if self.snr_basis not in SNR_BASES:
            raise ValueError(f"snr_basis must be one of {', '.join(SNR_BASES)}, got {self.snr_basis!r}")


@dataclass(frozen=True)
class Truth:
    """The per-data-set draws that a fresh replicate from the same generator reuses."""

    beta: np.ndarray
    scale: float
    block_shift_level: str = "b2"
    block_shifts: dict | None = None   # level -> shift before scaling (blocked scenarios)


def draw_truth(sc: Scenario, rng: np.random.Generator) -> Truth:
    p = len(model_terms(sc.x_coded.shape[1], "quadratic"))
    beta = np.concatenate([[QUAD_INTERCEPT], rng.standard_normal(p)])
    if sc.kind == "log":
        beta = np.concatenate([[np.log(QUAD_INTERCEPT)], rng.standard_normal(p)])
    shifts = None
    if sc.blocks is not None:  # one block, chosen at random, is shifted: "one day was different"
        levels = sorted(set(sc.blocks))
        hit = int(rng.integers(len(levels)))
        shifts = {lev: float(k == hit) for k, lev in enumerate(levels)}
    return Truth(beta, 1.0, block_shifts=shifts)


def blocked_design(x_coded: np.ndarray, n_blocks: int, seed: int, starts: int = 5) -> tuple[str, ...]:
    """Block labels ``B1``..``Bk`` for the runs of a design, as a designer would block it: centre
    points dealt round-robin across the blocks, the other runs dealt at random (seeded) into blocks
    that differ by at most one run, then improved by exchanging pairs of non-centre runs between
    blocks while that brings the block columns closer to orthogonal to the quadratic model (sum of
    squared canonical correlations); the best of ``starts`` such searches is kept."""
    rng = np.random.default_rng(seed)
    n = len(x_coded)
    centre = np.flatnonzero(np.all(np.abs(x_coded) < 1e-12, axis=1))
    rest = np.setdiff1d(np.arange(n), centre)
    X = model_matrix(x_coded, model_terms(x_coded.shape[1], "quadratic"))[:, 1:]
    Q = np.linalg.qr(X - X.mean(axis=0))[0]

    def cost(labels):
        B = np.column_stack([(labels == k).astype(float) for k in range(1, n_blocks)])
        Ub = np.linalg.qr(B - B.mean(axis=0))[0]
        return float(np.sum((Ub.T @ Q) ** 2))

    best, best_cost = None, np.inf
    for _ in range(starts):
        labels = np.empty(n, dtype=int)
        labels[centre] = np.arange(len(centre)) % n_blocks
        labels[rng.permutation(rest)] = (np.arange(len(rest)) + len(centre)) % n_blocks
        c = cost(labels)
        improved = True
        while improved:
            improved = False
            for i in rest:
                for j in rest:
                    if i < j and labels[i] != labels[j]:
                        labels[i], labels[j] = labels[j], labels[i]
                        c2 = cost(labels)
                        if c2 < c - 1e-12:
                            c, improved = c2, True
                        else:
                            labels[i], labels[j] = labels[j], labels[i]
        if c < best_cost - 1e-12:
            best, best_cost = labels.copy(), c
    return tuple(f"B{k + 1}" for k in best)


def planted_column(sc: Scenario, extras: dict, truth: Truth | None = None) -> np.ndarray:
    x = extras.get("x", sc.x_coded)
    if sc.kind == "a2b":
        return model_matrix(x, [sc.a2b_term], with_intercept=False)[:, 0]
    if sc.kind == "cube":
        return model_matrix(x, [sc.cube_term], with_intercept=False)[:, 0]
    if sc.kind == "covariate":
        return extras["aux"]
    if sc.kind == "drift":
        return extras["run"].astype(float)
    if sc.kind == "block" and sc.blocks is not None:
        return np.array([truth.block_shifts[b] for b in extras["block"]])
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


def make_dataset(sc: Scenario, truth: Truth, rng: np.random.Generator, with_mean: bool = False,
                 corrupt: bool = True, details: dict | None = None):
    """One data set from the generator (fresh extras and noise; the truth is held fixed). With
    ``with_mean`` also the noise-free response (the median for ``log``) of each run. ``corrupt``
    False leaves out the outlier shift; ``details`` (a dict) receives the shifted row, if any."""
    n = len(sc.x_coded)
    extras = {"aux": rng.standard_normal(n),
              "batch": np.array(["b1", "b2"] * (n // 2) + ["b1"] * (n % 2))[rng.permutation(n)],
              "run": rng.permutation(n) + 1}
    x = sc.x_coded
    if sc.blocks is not None:  # rows in run order: blocks in sequence, randomised within each
        b = np.asarray(sc.blocks, dtype=object)
        perm = np.concatenate([rng.permutation(np.flatnonzero(b == lev)) for lev in sorted(set(sc.blocks))])
        x = x[perm]
        extras.update(x=x, block=b[perm], run=np.arange(1, n + 1))
    if sc.aux_corr:
        a = (extras["aux"] - extras["aux"].mean()) / extras["aux"].std()
        w = rng.standard_normal(n)
        w = w - w.mean() - (w @ a) / (a @ a) * a
        extras["aux2"] = sc.aux_corr * a + np.sqrt(1 - sc.aux_corr**2) * w / w.std()
    X0 = model_matrix(x, model_terms(x.shape[1], "quadratic"))
    mu = X0 @ truth.beta
    if sc.kind == "log":
        mu_c = mu - mu.mean()
        amplitude = LOG_AMPLITUDE if sc.snr_basis == "lacking" else sc.snr * LOG_SIGMA
        mu = mu.mean() + mu_c * (amplitude / _rms(mu_c))
        y = np.exp(mu + log_noise_sd(sc, mu) * rng.standard_normal(n))
        mean = np.exp(mu)
    else:
        e = planted_column(sc, extras, truth)
        e = e - e.mean()
        rms = _rms(lacking_part(x, e) if sc.snr_basis == "lacking" else e)
        if sc.kind != "none" and rms < 1e-9 * max(_rms(e), 1e-300):
            raise ValueError(f"the planted {sc.kind} effect lies inside the base model's span on this design")
        if sc.kind != "none" and rms > 0:
            mu = mu + e * (sc.snr * SIGMA / rms)
        y = mu + SIGMA * rng.standard_normal(n)
        mean = mu
    if sc.outlier_sd is not None:
        row = int(rng.integers(n))
        shift = rng.uniform(*sc.outlier_sd) * SIGMA * rng.choice([-1.0, 1.0])
        if corrupt:
            y = y.copy()
            y[row] += shift
            if details is not None:
                details.update(shifted_row=row, shift_sd=shift / SIGMA)
    actual = np.column_stack([f.decode(x[:, j]) for j, f in enumerate(sc.factors)])
    df = pd.DataFrame(actual, columns=[f.name for f in sc.factors])
    df["aux"] = extras["aux"]
    if "aux2" in extras:
        df["aux2"] = extras["aux2"]
    df["batch"] = extras["batch"]
    if "block" in extras:
        df["block"] = extras["block"]
    df["run"] = extras["run"]
    df["y"] = y
    return (df, mean) if with_mean else df


def expected_key(sc: Scenario, factor_names) -> str:
    """The candidate key the planted effect should be found as."""
    from ..terms import term_label
    names = list(factor_names)
    return {"a2b": f"term:{term_label(sc.a2b_term, names)}", "cube": f"term:{term_label(sc.cube_term, names)}",
            "covariate": "covariate:aux", "drift": "run_order:run (linear drift)",
            "block": "block:block" if sc.blocks is not None else "block:batch",
            "log": "transform:log"}.get(sc.kind, "")


@dataclass(frozen=True)
class TrialOutcome:
    """What one seeded data set gave: the first effect added (key or ""), the keys of an ambiguous
    group (if the selection stopped on one), how many effects were added, and the RMSE of the base
    and final models on a fresh data set from the same generator (same truth, new noise and extras),
    and the RMSE the true noise-free response would have there (the floor no model can beat).
    Also: the keys of every effect added, whether the detection family rejected, the rows reported
    as outlying (0-based), the row shifted by the generator (-1 if none), the keys recorded as
    correlated with the first effect, and (blocked designs) the canonical correlation of the run
    column with the block columns after the base model."""

    first: str
    ambiguous: tuple[str, ...]
    n_added: int
    heldout_rmse_before: float
    heldout_rmse_after: float
    heldout_rmse_truth: float
    added: tuple[str, ...] = ()
    detected: bool = False
    outliers: tuple[int, ...] = ()
    shifted_row: int = -1
    correlated: tuple[str, ...] = ()
    run_block_corr: float = float("nan")

    @property
    def heldout_ratio(self) -> float:
        return self.heldout_rmse_after / self.heldout_rmse_before

    @property
    def heldout_ratio_truth(self) -> float:
        """The ratio the true model would reach: the best any correction can do."""
        return self.heldout_rmse_truth / self.heldout_rmse_before

    @property
    def term_or_transform_added(self) -> bool:
        return any(k.startswith(("term:", "transform:")) for k in self.added)


def trial(sc: Scenario, seed: int, cfg=None, *, column_tests: bool = True, outlier_tests: bool = True,
          order_column: str | None = "run") -> TrialOutcome:
    """Generate, diagnose (refit mode, order column ``run`` unless told otherwise) and score on fresh data."""
    from .core import build_diagnosis_problem, run
    from .select import SelectConfig
    cfg = cfg or SelectConfig()
    rng = np.random.default_rng(seed)
    truth = draw_truth(sc, rng)
    details: dict = {}
    df = make_dataset(sc, truth, rng, details=details)
    factors = list(sc.factors)
    prob = build_diagnosis_problem(df, factors, "y", order_column=order_column)
    diag, corr = run(prob, cfg, column_tests=column_tests, outlier_tests=outlier_tests)
    fresh_df, fresh_mean = make_dataset(sc, truth, rng, with_mean=True, corrupt=False)
    fresh = build_diagnosis_problem(fresh_df, factors, "y", order_column=order_column)
    before = float(np.sqrt(np.mean((fresh.y - corr.predict("base", fresh)) ** 2)))
    after = float(np.sqrt(np.mean((fresh.y - corr.predict("final", fresh)) ** 2))) if diag.effects else before
    amb = tuple(e.key for g in diag.ambiguous for e in g)
    floor = float(np.sqrt(np.mean((fresh.y - fresh_mean) ** 2)))
    keys = {c.label: c.key for c in prob.candidates}
    correlated = tuple(keys[c.label] for c in diag.effects[0].correlated) if diag.effects else ()
    rb = float("nan")
    if sc.blocks is not None:   # the run column's correlation with the block, declared or not
        rb = run_block_correlation(prob if order_column == "run" else
                                   build_diagnosis_problem(df, factors, "y", order_column="run"))
    return TrialOutcome(diag.effects[0].key if diag.effects else "", amb, len(diag.effects), before, after, floor,
                        tuple(e.key for e in diag.effects), diag.detected, tuple(o.row for o in diag.outliers),
                        details.get("shifted_row", -1), correlated, rb)


def conditional_power(sc: Scenario, seed: int, key: str, given: str | None = None, alpha: float = 0.05,
                      order_column: str | None = "run", family: bool = False) -> float:
    """Exact power, on the data set ``trial(sc, seed)`` diagnoses, of the partial F test of candidate
    ``key`` added to the base model (plus candidate ``given``, if named) at level ``alpha``: F is
    noncentral with noncentrality ||P mu||^2 / sigma^2, P the projection on the candidate's columns
    after the base model (and ``given``), mu the noise-free mean of the runs; its denominator is
    central because the truth lies in the model with the candidate. With ``family`` the level is
    alpha / m, m the number of tests in the selection's first Holm family on that data set (what
    the candidate needs when it has the smallest p value). An oracle: it knows mu and sigma."""
    from ..designs.discriminate import f_test_power
    from .attribute import CandidatePack, score_candidates
    from .core import build_diagnosis_problem
    from .linalg import orthonormal_basis, residualise
    rng = np.random.default_rng(seed)
    truth = draw_truth(sc, rng)
    df_, mean = make_dataset(sc, truth, rng, with_mean=True)
    prob = build_diagnosis_problem(df_, list(sc.factors), "y", order_column=order_column)
    cols = {c.key: c.columns for c in prob.candidates if c.columns is not None}
    Q = orthonormal_basis(np.hstack([prob.X0] + ([cols[given]] if given else [])))
    U = orthonormal_basis(residualise(Q, cols[key]))
    k = U.shape[1]
    df2 = len(mean) - Q.shape[1] - k
    lam = float(np.sum((U.T @ mean) ** 2)) / SIGMA**2
    level = alpha
    if family:
        pack = CandidatePack.build(prob.candidates)
        ypos = prob.y if np.all(prob.y > 0) else None
        s0 = score_candidates(prob.y - prob.offset, prob.X0, pack, np.ones(len(prob.candidates), bool), ypos, False)
        is_tr = np.array([c.kind == "transform" for c in prob.candidates])
        finite = np.isfinite(s0.p)
        level = alpha / int(finite[~is_tr].sum() + finite[is_tr].any())  # the transforms are one test
    return f_test_power(lam, k, df2, level)  # alpha at lam = 0, where scipy's ncf.sf is negative


def run_block_correlation(prob) -> float:
    """Largest canonical correlation between the run column (linear) and the block indicator
    columns, both after the base model's columns: how far run order stands in for the block."""
    from .linalg import orthonormal_basis, residualise
    cols = {c.key: c.columns for c in prob.candidates if c.columns is not None}
    Q = orthonormal_basis(prob.X0)
    U = orthonormal_basis(residualise(Q, cols["block:block"]))
    v = residualise(Q, cols["run_order:run (linear drift)"])[:, 0]
    return float(np.linalg.norm(U.T @ (v / np.linalg.norm(v))))


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Exact two-sided binomial confidence interval for k successes in n trials."""
    from scipy import stats
    a = 1 - level
    lo = 0.0 if k == 0 else float(stats.beta.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(stats.beta.ppf(1 - a / 2, k + 1, n - k))
    return lo, hi
