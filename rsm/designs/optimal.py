"""Exact D- and I-optimal designs over a finite candidate set, optionally given runs that are
fixed (augmentation: the existing runs are kept, never moved).

Everything is in coded units (factors on [-1, +1]) on the model matrix F of the model's terms
(intercept included):

- D: maximise log det(F'F) (D-efficiency 100 det(F'F / n)^(1/p) is reported),
- I: minimise the average prediction variance over the region, trace(W (F'F)^-1) with W the mean of
  f(x) f(x)' over the candidate grid (a uniform measure on the region, constraints included).

The search is Fedorov's exchange: from a start design, swap the design run and the candidate whose
exchange improves the criterion most (rank-one updates of (F'F)^-1), until no swap improves it by
more than a relative 1e-10. Runs may repeat a candidate. Several random starts (seeded) are tried,
plus pydoe's modified-Fedorov design when the model is a full polynomial and nothing is fixed;
the best is kept.

Blocks: when the fixed runs carry block labels, the new runs form a block of their own (they are
run later) and every block has its own intercept, so F gains one indicator column per block but
the first. The criterion is then that of the blocked model: D on the whole information matrix
(block effects as nuisance parameters), I the average variance of a prediction in the new block.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import RsmInputError
from ..terms import Term, model_matrix

# The candidate grid is a full factorial of --candidate-levels per factor, and every exchange step
# scans all of it: 100,000 candidates (as many as a design may have runs) take ~30 s for a 6-run
# D-optimal design and minutes for rsm augment on two cores; 3 levels on 10 factors are 59,049.
# --candidate-levels 100000 on 3 factors would have been 1e15 points, an allocation that never ends.
MAX_CANDIDATES = 100_000

# The exchange's work grows faster than linearly in the runs (100 / 200 / 400 runs of a quadratic
# in two factors: 5 / 11 / 33 s on this 2-core machine) and linearly in the starts, each a full
# exchange: these bounds keep a request at most minutes; RSM designs have tens of runs.
MAX_EXCHANGE_RUNS = 1000
MAX_STARTS = 1000

CRITERIA = ("D", "I")
RIDGE = 1e-8  # regularises a singular start design; the final criterion is computed without it


@dataclass(frozen=True, eq=False)
class OptimalDesign:
    """Chosen runs (coded) and how good they are."""

    coded: np.ndarray           # (n_fixed + n_new, k): fixed runs first, unchanged, then the new ones
    n_fixed: int
    criterion: str
    log_det: float              # log det(F'F) of the whole design
    d_efficiency_percent: float
    average_variance: float     # trace(W (F'F)^-1): average prediction variance / sigma^2 over the region
    starts: int


def check_exchange_effort(n_runs: int, starts: int) -> None:
    """The runs and starts an exchange is asked for, each within its bound; one-line RsmInputError."""
    if n_runs < 1:
        raise RsmInputError("--runs must be at least 1")
    if n_runs > MAX_EXCHANGE_RUNS:
        raise RsmInputError(f"--runs {n_runs} is more than {MAX_EXCHANGE_RUNS:,} (the exchange's work grows "
                            "faster than the runs)")
    if starts < 1:
        raise RsmInputError("--starts must be at least 1")
    if starts > MAX_STARTS:
        raise RsmInputError(f"--starts {starts} is more than {MAX_STARTS:,}")


def candidate_levels(n_factors: int, asked: int | None = None) -> int:
    """The levels per factor of the candidate grid: ``asked`` (--candidate-levels) when given, else 5
    up to 4 factors and 3 beyond (the grid grows as levels^factors)."""
    if asked is not None:
        return asked
    return 5 if n_factors <= 4 else 3


def candidate_grid(n_factors: int, levels: int, constraints=(), factors=None) -> np.ndarray:
    """The coded factor box as a grid of ``levels`` per factor, minus the points that break a
    linear constraint (``LinearConstraint`` in actual units, so ``factors`` are needed with them)."""
    from . import pydoe_backend

    if levels < 2:
        raise RsmInputError("--candidate-levels must be at least 2")
    if levels ** n_factors > MAX_CANDIDATES:
        size = levels ** n_factors
        shown = f"{size:,}" if size < 10**15 else f"{float(size):.3g}"
        raise RsmInputError(f"--candidate-levels {levels} on {n_factors} factors would give {shown} candidate points; "
                            f"at most {MAX_CANDIDATES:,} are searched")
    grid = pydoe_backend.grid_candidates(n_factors, levels)
    if constraints:
        actual = np.column_stack([f.decode(grid[:, j]) for j, f in enumerate(factors)])
        keep = np.ones(len(grid), dtype=bool)
        for c in constraints:
            scale = max(1.0, abs(c.rhs), float(np.max(np.abs(actual @ np.asarray(c.coefs)))))
            keep &= c.slack(actual) >= -1e-9 * scale
        grid = grid[keep]
    if len(grid) == 0:
        raise RsmInputError("no candidate point satisfies the constraints: the candidate region is empty")
    return grid


def moment_matrix(F_candidates: np.ndarray) -> np.ndarray:
    return F_candidates.T @ F_candidates / len(F_candidates)


def _logdet(M: np.ndarray) -> float:
    sign, value = np.linalg.slogdet(M)
    return float(value) if sign > 0 else -np.inf


def _avg_var(M: np.ndarray, W: np.ndarray) -> float:
    try:
        return float(np.trace(W @ np.linalg.inv(M))) if _logdet(M) > -np.inf else np.inf
    except np.linalg.LinAlgError:
        return np.inf


def _score(M: np.ndarray, criterion: str, W: np.ndarray) -> float:
    """Larger is better for both criteria."""
    return _logdet(M) if criterion == "D" else -_avg_var(M, W)


def exchange(F_cand: np.ndarray, start: np.ndarray, criterion: str, W: np.ndarray, F_fixed: np.ndarray | None = None,
             max_passes: int = 500) -> np.ndarray:
    """Fedorov exchange from ``start`` (candidate indices of the free runs); returns the final indices."""
    idx = np.array(start, dtype=int)
    p = F_cand.shape[1]
    fixed = np.zeros((p, p)) if F_fixed is None or len(F_fixed) == 0 else F_fixed.T @ F_fixed
    ridge = RIDGE * np.eye(p)
    for _ in range(max_passes):
        M = fixed + F_cand[idx].T @ F_cand[idx]
        Minv = np.linalg.inv(M + ridge)
        current = _score(M + ridge, criterion, W)
        best_gain, best = 0.0, None
        for i in range(len(idx)):
            f = F_cand[idx[i]]
            d_i = f @ Minv @ f
            if d_i >= 1.0 - 1e-12:  # removing this run makes M singular: never an improvement
                continue
            u = Minv @ f
            A = Minv + np.outer(u, u) / (1.0 - d_i)           # (M - f f')^-1
            AF = F_cand @ A                                    # rows f_j' A
            g = np.einsum("ij,ij->i", AF, F_cand)              # f_j' A f_j
            if criterion == "D":
                # log det(M - f f' + f_j f_j') - log det M = log((1 - d_i)(1 + g_j))
                gain = np.log1p(-d_i) + np.log1p(g)
            else:
                trace_A = np.trace(W @ A)
                h = np.einsum("ij,jk,ik->i", AF, W, AF)        # f_j' A W A f_j
                gain = (h / (1.0 + g) - trace_A) - current       # -(new trace) - (-old trace)
            j = int(np.argmax(gain))
            if gain[j] > best_gain:
                best_gain, best = float(gain[j]), (i, j)
        if best is None or best_gain <= 1e-10 * max(1.0, abs(current)):
            break
        idx[best[0]] = best[1]
    return idx


def block_indicators(fixed_blocks, n_candidates: int) -> tuple[np.ndarray, np.ndarray]:
    """Indicator columns of the blocked model for fixed runs labelled ``fixed_blocks`` and new runs
    in a new block: one column per block but the first (the intercept's), the new block last.
    Returns (columns of the fixed runs, columns of the candidates)."""
    labels = list(fixed_blocks)
    levels = list(dict.fromkeys(labels))  # first-seen order: the first block is the reference
    fixed_cols = np.zeros((len(labels), len(levels)))
    for i, label in enumerate(labels):
        j = levels.index(label)
        if j:
            fixed_cols[i, j - 1] = 1.0
    cand_cols = np.zeros((n_candidates, len(levels)))
    cand_cols[:, -1] = 1.0
    return fixed_cols, cand_cols


def optimal_design(candidates: np.ndarray, terms: list[Term], n_runs: int, criterion: str = "D",
                   fixed: np.ndarray | None = None, starts: int = 10, seed: int = 0,
                   extra_starts=(), fixed_blocks=None) -> OptimalDesign:
    """``n_runs`` new runs from ``candidates`` (coded) that optimise ``criterion`` for the model
    ``terms`` given the ``fixed`` runs (coded, kept first and unchanged). ``extra_starts`` are
    further start designs (coded arrays of n_runs points, snapped to their nearest candidates).
    ``fixed_blocks`` (one label per fixed run) puts the new runs in a new block and the block
    effects into the model (see the module's docstring)."""
    if criterion not in CRITERIA:
        raise RsmInputError(f"--criterion must be one of {', '.join(CRITERIA)}")
    if n_runs < 1:
        raise RsmInputError("--runs must be at least 1")
    fixed = np.empty((0, candidates.shape[1])) if fixed is None else np.atleast_2d(np.asarray(fixed, dtype=float))
    F_cand = model_matrix(candidates, terms)
    F_fixed = model_matrix(fixed, terms) if len(fixed) else np.empty((0, F_cand.shape[1]))
    blocked = fixed_blocks is not None and len(fixed) > 0
    if blocked:
        if len(fixed_blocks) != len(fixed):
            raise ValueError("fixed_blocks needs one label per fixed run")
        fixed_cols, cand_cols = block_indicators(fixed_blocks, len(candidates))
        F_fixed, F_cand = np.hstack([F_fixed, fixed_cols]), np.hstack([F_cand, cand_cols])
    p = F_cand.shape[1]
    if len(fixed) + n_runs < p:
        with_blocks = " (block effects included)" if blocked else ""
        raise RsmInputError(f"{len(fixed) + n_runs} runs cannot estimate a model with {p} coefficients{with_blocks}; "
                            f"ask for at least {p - len(fixed)} runs")
    if np.linalg.matrix_rank(np.vstack([F_fixed, F_cand])) < p:
        raise RsmInputError("the candidate region cannot support the model (its points do not estimate every term); "
                            "use more --candidate-levels, a smaller --model or looser constraints")
    W = moment_matrix(F_cand)
    rng = np.random.default_rng(seed)
    start_sets = [rng.integers(0, len(candidates), n_runs) for _ in range(starts)]
    for pts in extra_starts:
        pts = np.atleast_2d(pts)
        start_sets.append(np.argmin(((pts[:, None, :] - candidates[None, :, :]) ** 2).sum(axis=2), axis=1))
    best, best_score = None, -np.inf
    for start in start_sets:
        idx = exchange(F_cand, start, criterion, W, F_fixed)
        M = F_fixed.T @ F_fixed + F_cand[idx].T @ F_cand[idx]
        s = _score(M, criterion, W)
        if s > best_score + 1e-12 * max(1.0, abs(best_score)) or best is None:
            best, best_score = idx, s
    coded = np.vstack([fixed, candidates[best]])
    F = np.vstack([F_fixed, F_cand[best]])
    M = F.T @ F
    if _logdet(M) == -np.inf:
        raise RsmInputError("no design found that estimates every term of the model in this candidate region")
    return OptimalDesign(coded, len(fixed), criterion, _logdet(M), d_efficiency_percent(F), _avg_var(M, W),
                         len(start_sets))


def d_efficiency_percent(F: np.ndarray) -> float:
    """100 det(F'F / n)^(1/p): 100 for an orthogonal design with columns of mean square 1."""
    n, p = F.shape
    ld = _logdet(F.T @ F / n)
    return float(100.0 * np.exp(ld / p)) if ld > -np.inf else 0.0
