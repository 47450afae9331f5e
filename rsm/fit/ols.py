"""Ordinary least squares in coded units with Design-Expert's ANOVA (Type III partial sums
of squares), fit statistics, coefficients in coded and actual units, per-run diagnostics and
a Box-Cox check. Everything is computed from arrays; statsmodels does the regression."""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from math import comb

import numpy as np
import statsmodels.api as sm
from scipy import stats
from statsmodels.stats.outliers_influence import OLSInfluence, variance_inflation_factor
from statsmodels.tools.sm_exceptions import SingularMatrixWarning

from ..errors import RsmInputError
from ..factors import Factor
from ..terms import Term, aliased_columns, intercept, model_matrix, required_by, term_label
from .boxcox import ln_residual_ss
from .lack_of_fit import lack_of_fit
from .model import FittedModel

ALPHA = 0.05
# A leverage this close to 1 is 1 (the run alone at its point): its leave-one-out measures are undefined.
LEVERAGE_ONE_TOL = 1e-10


@dataclass(frozen=True)
class AnovaRow:
    """One ANOVA row; ``term`` is None for Model, Residual, Lack of Fit, Pure Error, Cor Total."""

    source: str
    term: Term | None
    sum_sq: float
    df: int
    mean_sq: float | None = None
    F: float | None = None
    p: float | None = None

    @property
    def significant(self) -> bool | None:
        return None if self.p is None else bool(self.p < ALPHA)


@dataclass(frozen=True)
class FitStatistics:
    std_dev: float
    mean: float
    cv_percent: float
    r2: float
    adj_r2: float
    pred_r2: float
    press: float
    adeq_precision: float


@dataclass(frozen=True)
class Coefficient:
    term: Term
    estimate: float
    se: float
    ci_low: float
    ci_high: float
    vif: float | None  # None for the intercept


@dataclass(frozen=True, eq=False)
class RunDiagnostics:
    """Per-run influence measures (arrays of length n_runs)."""

    actual: np.ndarray
    predicted: np.ndarray
    residual: np.ndarray
    leverage: np.ndarray
    studentized: np.ndarray
    externally_studentized: np.ndarray
    cooks_distance: np.ndarray
    dffits: np.ndarray


@dataclass(frozen=True, eq=False)
class BoxCox:
    """Box-Cox profile: ln(residual SS) of the geometric-mean-scaled transform against lambda."""

    lambdas: np.ndarray
    ln_rss: np.ndarray
    lambda_best: float
    ci_low: float
    ci_high: float
    lambda_current: float
    recommended: bool
    recommendation: str
    profile_step: int = 10   # the fit JSON stores every profile_step-th point of the profile


@dataclass(frozen=True, eq=False)
class BlockEffects:
    """Fixed block effects in sum-to-zero coding: each level's shift from the average block
    (they sum to zero), with standard errors; the model's intercept is the average block's."""

    column: str
    levels: tuple[str, ...]
    effects: np.ndarray
    se: np.ndarray
    sum_sq: float        # sequential SS of the blocks, entered first (adjusted for the mean only)
    df: int


def block_levels(labels) -> tuple[str, ...]:
    """Block labels in a stable order: numerically when every label is a number, else as text."""
    text = [str(v) for v in labels]
    unique = sorted(set(text))
    try:
        return tuple(sorted(unique, key=float))
    except ValueError:
        return tuple(unique)


def block_columns(labels, levels: tuple[str, ...]) -> np.ndarray:
    """Sum-to-zero dummies (n, b - 1): level j < b-1 is e_j, the last level is -1 in every column."""
    text = np.array([str(v) for v in labels])
    Z = np.zeros((len(text), len(levels) - 1))
    for j, lev in enumerate(levels[:-1]):
        Z[text == lev, j] = 1.0
    Z[text == levels[-1], :] = -1.0
    return Z


@dataclass(frozen=True, eq=False)
class ResponseFit:
    """Everything ``rsm fit`` reports for one response, statsmodels' results included."""

    response: str
    factors: tuple[Factor, ...]
    terms: tuple[Term, ...]
    model: FittedModel
    anova: tuple[AnovaRow, ...]
    fit: FitStatistics
    coded: tuple[Coefficient, ...]
    actual: tuple[Coefficient, ...]
    diagnostics: RunDiagnostics
    box_cox: BoxCox
    results: object = field(repr=False)  # statsmodels RegressionResults on the coded model matrix
    blocks: "BlockEffects | None" = None
    canonical: object = None             # rsm.fit.canonical.Canonical for a second-order model, else None

    @property
    def names(self) -> list[str]:
        return [f.name for f in self.factors]

    def label(self, term: Term) -> str:
        return term_label(term, self.names)

    def anova_row(self, source: str) -> AnovaRow:
        for row in self.anova:
            if row.source == source:
                return row
        raise KeyError(source)

    TABLES = ("anova", "fit", "coefficients_coded", "coefficients_actual", "diagnostics", "blocks", "canonical")

    def to_frame(self, table: str = "anova"):
        """One of this fit's tables as a DataFrame (the rows ``rsm fit`` writes as NAME_RESPONSE_TABLE.csv):
        ``anova``, ``fit`` (statistics), ``coefficients_coded``, ``coefficients_actual``,
        ``diagnostics`` (per run), ``blocks`` (a blocked fit) or ``canonical`` (a second-order model)."""
        from . import tables

        makers = {"anova": tables.anova_frame, "fit": tables.fit_stats_frame,
                  "coefficients_coded": lambda r: tables.coefficients_frame(r, "coded"),
                  "coefficients_actual": lambda r: tables.coefficients_frame(r, "actual"),
                  "diagnostics": tables.diagnostics_frame, "blocks": tables.blocks_frame,
                  "canonical": tables.canonical_frame}
        if table not in makers:
            raise ValueError(f"table must be one of {', '.join(self.TABLES)}, not {table!r}")
        if (table == "blocks" and self.blocks is None) or (table == "canonical" and self.canonical is None):
            raise ValueError(f"this fit has no {table} (no blocks / not a second-order model)")
        return makers[table](self)

    def equation(self, units: str = "coded") -> str:
        coefs = self.coded if units == "coded" else self.actual
        left = f"logit({self.response})" if self.model.scale == "logit" else self.response   # rsm.fit.logit
        return format_equation(left, coefs, self.names, coded=units == "coded")


def _type3_sum_sq(results, j: int) -> float:
    """Partial SS of coefficient j: F of dropping it alone, times the residual mean square. For an
    exact fit (no residual) the F test is undefined; the partial SS is then the residual SS of the
    model refitted without column j."""
    if not results.mse_resid > 0:
        X, y = results.model.exog, results.model.endog
        reduced = np.delete(X, j, axis=1)
        beta = np.linalg.lstsq(reduced, y, rcond=None)[0]
        return float(np.sum((y - reduced @ beta) ** 2))
    r = np.zeros(len(results.params))
    r[j] = 1.0
    return float(results.f_test(r).fvalue) * float(results.mse_resid)


def anova_table(results, x: np.ndarray, y: np.ndarray, terms: list[Term], names: list[str],
                block_codes: np.ndarray | None = None) -> list[AnovaRow]:
    """Design-Expert's rows. With blocks (their dummies the last columns of the regression), a Block
    row carries the blocks' sequential SS (entered first, adjusted for the mean only) and, as in
    Design-Expert, no F test: blocks restrict the randomisation, so their F ratio tests nothing the
    experiment randomised. The Model row is then the terms' SS after the blocks, and pure error is
    the spread of replicates within a block."""
    n, p_all = len(y), len(results.params)
    p = len(terms) + 1
    mse = float(results.mse_resid)
    df_res = int(round(results.df_resid))
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    ss_res = float(results.ssr)
    ss_block, df_block = 0.0, 0
    if block_codes is not None:
        codes = np.unique(block_codes, return_inverse=True)[1].ravel()
        means = np.bincount(codes, weights=y) / np.bincount(codes)
        ss_block = float(np.sum(np.bincount(codes) * (means - y.mean()) ** 2))
        df_block = p_all - p
    ss_model = ss_tot - ss_block - ss_res

    def f_row(source, term, ss, df):
        F = (ss / df) / mse if mse > 0 else np.inf
        return AnovaRow(source, term, ss, df, ss / df, F, float(stats.f.sf(F, df, df_res)))

    rows = []
    if block_codes is not None:
        rows.append(AnovaRow("Block", None, ss_block, df_block, ss_block / df_block))
    rows.append(f_row("Model", None, ss_model, p - 1))
    for j, term in enumerate(terms, start=1):
        rows.append(f_row(term_label(term, names), term, _type3_sum_sq(results, j), 1))
    rows.append(AnovaRow("Residual", None, ss_res, df_res, mse))
    points = x if block_codes is None else np.column_stack([x, block_codes])
    lof = lack_of_fit(points, y, ss_res, p_all)
    if lof is not None:
        rows.append(AnovaRow("Lack of Fit", None, lof.ss_lof, lof.df_lof, lof.ss_lof / lof.df_lof, lof.f, lof.p))
        rows.append(AnovaRow("Pure Error", None, lof.ss_pe, lof.df_pe, lof.ss_pe / lof.df_pe))
    rows.append(AnovaRow("Cor Total", None, ss_tot, n - 1))
    return rows


def fit_statistics(results, X: np.ndarray, y: np.ndarray, ss_block: float = 0.0, df_block: int = 0) -> FitStatistics:
    """Design-Expert's statistics; with blocks, R-squared and its adjusted and predicted forms are
    taken over the total after the blocks (Cor Total minus the Block SS), as Design-Expert does."""
    n, p = X.shape
    h = OLSInfluence(results).hat_matrix_diag
    ss_tot = float(np.sum((y - y.mean()) ** 2)) - ss_block
    ss_res = float(results.ssr)
    df_res = n - p
    sd = float(np.sqrt(results.mse_resid))
    fitted = results.fittedvalues
    nan = float("nan")
    # A run with leverage 1 has no leave-one-out prediction (PRESS undefined); an exact fit has no
    # noise to compare the signal with (Adeq Precision undefined); a zero mean has no C.V.%.
    # Each is then NaN (null in the JSON), not a division by zero.
    press = float(np.sum((results.resid / (1.0 - h)) ** 2)) if np.all(h < 1.0 - LEVERAGE_ONE_TOL) else nan
    mse = float(results.mse_resid)
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else nan
    adj = 1.0 - (ss_res / df_res) / (ss_tot / (n - 1 - df_block)) if ss_tot > 0 and df_res > 0 else nan
    # Design-Expert: signal range over the average prediction variance, V(yhat) averaged = p * sigma^2 / n
    adeq = float((fitted.max() - fitted.min()) / np.sqrt(p * mse / n)) if mse > 0 else nan
    mean = float(y.mean())
    cv = 100.0 * sd / mean if mean != 0 else nan
    pred_r2 = 1.0 - press / ss_tot if ss_tot > 0 else nan
    return FitStatistics(sd, mean, cv, float(r2), float(adj), pred_r2, press, adeq)


def _vifs(X: np.ndarray) -> list[float | None]:
    """VIF of every non-intercept column (X includes the intercept column first)."""
    out: list[float | None] = [None]
    # In actual units the columns can be badly scaled; statsmodels then warns that the VIFs may be
    # inaccurate. The VIFs that matter are the coded ones (Design-Expert reports those).
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for j in range(1, X.shape[1]):
            out.append(float(variance_inflation_factor(X, j)))
    return out


def _coefficients(terms_all: list[Term], beta, cov, vifs, df_res) -> tuple[Coefficient, ...]:
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    t = stats.t.ppf(1 - ALPHA / 2, df_res)
    return tuple(Coefficient(term, float(b), float(s), float(b - t * s), float(b + t * s), v)
                 for term, b, s, v in zip(terms_all, beta, se, vifs))


def coded_to_actual_matrix(terms_all: list[Term], factors: list[Factor]) -> np.ndarray:
    """T such that actual coefficients = T @ coded coefficients, for a hierarchical model.

    Each coded monomial prod((x_j - m_j) / h_j)^p_j expands, by the binomial theorem, into
    actual monomials of lower or equal powers, which a hierarchical model contains."""
    index = {t: i for i, t in enumerate(terms_all)}
    T = np.zeros((len(terms_all), len(terms_all)))
    for col, term in enumerate(terms_all):
        # expansion as {actual monomial: coefficient}
        expansion = {tuple(0 for _ in term): 1.0}
        for j, power in enumerate(term):
            if not power:
                continue
            m, h = factors[j].centre, factors[j].half_range
            new = {}
            for mono, c in expansion.items():
                for k in range(power + 1):
                    mk = list(mono)
                    mk[j] += k
                    new[tuple(mk)] = new.get(tuple(mk), 0.0) + c * comb(power, k) * (-m) ** (power - k) / h**power
            expansion = new
        for mono, c in expansion.items():
            if mono not in index:
                raise RsmInputError("the model is not hierarchical, so it has no equation in actual units")
            T[index[mono], col] += c
    return T


def box_cox(X: np.ndarray, y: np.ndarray, lambda_current: float = 1.0) -> BoxCox:
    """Box-Cox profile over lambda in [-3, 3] with Design-Expert's 95% interval:
    ln RSS(lambda) <= ln RSS_min + ln(1 + t^2(alpha/2, df) / df)."""
    lambdas = np.round(np.arange(-3.0, 3.0 + 1e-9, 0.01), 2)
    if np.any(y <= 0):
        nan = float("nan")
        return BoxCox(lambdas, np.full_like(lambdas, np.nan), nan, nan, nan, lambda_current, False,
                      "not applicable: the response has values <= 0")
    ln_rss = ln_residual_ss(y, X, lambdas)
    if not np.all(np.isfinite(ln_rss)):
        nan = float("nan")
        return BoxCox(lambdas, np.where(np.isfinite(ln_rss), ln_rss, np.nan), nan, nan, nan, lambda_current, False,
                      "not applicable: the response spans too many decades for the transforms in floating point")
    df = len(y) - X.shape[1]
    limit = ln_rss.min() + np.log1p(stats.t.ppf(1 - ALPHA / 2, df) ** 2 / df)
    inside = lambdas[ln_rss <= limit]
    best = float(lambdas[np.argmin(ln_rss)])
    lo, hi = float(inside.min()), float(inside.max())
    if lo <= lambda_current <= hi:
        return BoxCox(lambdas, ln_rss, best, lo, hi, lambda_current, False,
                      f"none: lambda = {lambda_current:g} lies in the 95% interval [{lo:.2f}, {hi:.2f}]")
    standard = {-1.0: "inverse", -0.5: "inverse square root", 0.0: "natural log", 0.5: "square root"}
    choices = [lam for lam in standard if lo <= lam <= hi]
    if choices:
        lam = min(choices, key=lambda v: abs(v - best))
        text = f"{standard[lam]} (lambda = {lam:g}); best lambda {best:.2f}, 95% interval [{lo:.2f}, {hi:.2f}]"
    else:
        text = f"power lambda = {best:.2f}; 95% interval [{lo:.2f}, {hi:.2f}]"
    return BoxCox(lambdas, ln_rss, best, lo, hi, lambda_current, True, text)


def _aliasing_message(response: str, X: np.ndarray, factors: list[Factor], terms: list[Term], levels) -> str:
    """One line naming the columns the runs cannot tell apart, and what to do about it."""
    names = [f.name for f in factors]
    labels = ["intercept"] + [term_label(t, names) for t in terms]
    labels += [f"block {lev}" for lev in (levels[:-1] if levels else ())]   # sum-to-zero: one column fewer
    missing, aliased = aliased_columns(X, labels)
    what = "the terms and blocks" if levels else "every term of the model"
    which = (f": {', '.join(aliased)} are linearly dependent on these runs"
             f"{f' ({missing} combinations)' if missing > 1 else ''}" if aliased else " (aliased terms)")
    squares = [term_label(t, names) for t in terms if max(t) == 2 and sum(t) == 2]
    hint = ("; a Box-Behnken or central composite design needs centre runs to separate the squares "
            "from the intercept (rsm design --center)" if "intercept" in aliased and set(squares) & set(aliased) else "")
    return f"{response}: the design cannot estimate {what}{which}{hint}; choose a smaller --model or add runs"


def fit_response(x_actual: np.ndarray, y: np.ndarray, factors: list[Factor], terms: list[Term],
                 response: str = "y", blocks=None, block_column: str = "block") -> ResponseFit:
    """Fit ``y`` on the polynomial ``terms`` of the coded factors and compute every report.

    ``blocks`` (one label per run) adds fixed block effects in sum-to-zero coding: coefficients,
    equations and the stored model are then those of the average block."""
    from .canonical import canonical_analysis

    names = [f.name for f in factors]
    coded = np.column_stack([f.code(x_actual[:, j]) for j, f in enumerate(factors)])
    X = model_matrix(coded, terms)
    n, p = X.shape
    block_fit = None
    if blocks is not None:
        levels = block_levels(blocks)
        text = np.array([str(v) for v in blocks])
        counts = {lev: int(np.sum(text == lev)) for lev in levels}
        if len(levels) < 2:
            raise RsmInputError(f"block column {block_column!r} has a single level ({levels[0]}); drop --block")
        lonely = [lev for lev, c in counts.items() if c < 2]
        if lonely:
            raise RsmInputError(f"block {lonely[0]!r} of {block_column!r} has one run: its effect would fit that run "
                                "exactly; merge it with another block")
        Xb = np.hstack([X, block_columns(blocks, levels)])
    else:
        Xb = X
    n_all = Xb.shape[1]
    if n <= n_all:
        raise RsmInputError(f"{response}: {n} runs cannot fit a model with {n_all} coefficients "
                            f"(need at least {n_all + 1}); choose a smaller --model")
    if np.linalg.matrix_rank(Xb) < n_all:
        raise RsmInputError(_aliasing_message(response, Xb, factors, terms, levels if blocks is not None else ()))
    results = sm.OLS(y, Xb).fit()
    terms_all = [intercept(len(factors))] + list(terms)
    df_res = n - n_all
    cov_all = np.asarray(results.cov_params())
    params = np.asarray(results.params)[:p]
    cov = cov_all[:p, :p]
    vifs = _vifs(Xb)[:p]
    coded_coefs = _coefficients(terms_all, params, cov, vifs, df_res)
    T = coded_to_actual_matrix(terms_all, factors)
    with np.errstate(all="ignore"):  # far from the origin the actual-unit coefficients can overflow (null in JSON)
        beta_actual = T @ params
        actual_vifs = _vifs(np.hstack([model_matrix(x_actual, terms), Xb[:, p:]]))[:p]
        actual_coefs = _coefficients(terms_all, beta_actual, T @ cov @ T.T, actual_vifs, df_res)
    infl = OLSInfluence(results)
    # A run with leverage 1 leaves a rank-deficient design when it is left out: its leave-one-out
    # measures are then undefined (NaN, null in the JSON), and statsmodels' warning says nothing more.
    with np.errstate(divide="ignore", invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", SingularMatrixWarning)
        leverage = np.asarray(infl.hat_matrix_diag, float)
        # "leverage 1" in floating point is 1 to round-off (1 - 2e-16, say): its residual is round-off
        # too, and dividing it by sqrt(1 - h) gave a Cook's distance of 1e12 on a CCD's lone centre run.
        alone = leverage > 1.0 - LEVERAGE_ONE_TOL
        undefined = lambda a: np.where(alone, np.nan, np.asarray(a, float))  # noqa: E731
        diag = RunDiagnostics(y, results.fittedvalues, results.resid, leverage,
                              undefined(infl.resid_studentized_internal), undefined(infl.resid_studentized_external),
                              undefined(infl.cooks_distance[0]), undefined(infl.dffits[0]))
    model = FittedModel(response, tuple(factors), tuple(terms), params, cov, float(np.sqrt(results.mse_resid)), df_res)
    anova = tuple(anova_table(results, x_actual, y, list(terms), names,
                              None if blocks is None else np.array([levels.index(str(v)) for v in blocks])))
    ss_block, df_block = 0.0, 0
    if blocks is not None:
        gamma = np.asarray(results.params)[p:]
        C = np.vstack([np.eye(len(levels) - 1), -np.ones((1, len(levels) - 1))])  # level effects = C @ gamma
        Vg = cov_all[p:, p:]
        block_row = anova[0]
        ss_block, df_block = block_row.sum_sq, block_row.df
        block_fit = BlockEffects(block_column, levels, C @ gamma, np.sqrt(np.einsum("ij,jk,ik->i", C, Vg, C)),
                                 ss_block, df_block)
    return ResponseFit(response, tuple(factors), tuple(terms), model, anova,
                       fit_statistics(results, Xb, y, ss_block, df_block), coded_coefs, actual_coefs, diag,
                       box_cox(Xb, y), results, block_fit, canonical_analysis(list(terms), params, factors))


def backward_eliminate(x_actual, y, factors, terms, response="y", alpha_out: float = 0.1, blocks=None,
                       block_column: str = "block") -> ResponseFit:
    """Drop, one at a time, the term with the largest p-value above ``alpha_out`` among those no
    other term contains (so the model stays hierarchical), refitting after each drop."""
    terms = list(terms)
    fit = fit_response(x_actual, y, factors, terms, response, blocks, block_column)
    while terms:
        removable = [row for row in fit.anova if row.term is not None and not required_by(row.term, terms)]
        worst = max(removable, key=lambda r: r.p, default=None)
        if worst is None or worst.p <= alpha_out:
            break
        terms.remove(worst.term)
        fit = fit_response(x_actual, y, factors, terms, response, blocks, block_column)
    return fit


def format_equation(response: str, coefs, names: list[str], coded: bool) -> str:
    parts = []
    for c in coefs:
        label = term_label(c.term, [("" if not coded else "") + n for n in names])
        label = "" if label == "intercept" else label.replace(":", " * ")
        value = f"{c.estimate:.6g}"
        if not parts:
            parts.append(value if not label else f"{value} * {label}")
        else:
            sign = "-" if c.estimate < 0 else "+"
            parts.append(f"{sign} {abs(c.estimate):.6g}" + (f" * {label}" if label else ""))
    units = "coded factors" if coded else "actual factors"
    return f"{response} = " + " ".join(parts) + f"   ({units})"
