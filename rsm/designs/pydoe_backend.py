"""The one module that calls pydoe (the maintained continuation of pyDOE3), so the choice of
design library stays easy to change. Every function returns a design in coded units, and checks
the number of runs before pydoe allocates it (``--levels 100000`` on two factors would be 149 GiB)."""
from __future__ import annotations

import math

import numpy as np

from ..errors import RsmInputError

# More runs than any campaign of this solver could finish (at ~2 s a run, 100,000 runs are
# two days on two cores); a larger request is a typing error, not a design.
MAX_DESIGN_RUNS = 100_000


def require_factors(n_factors: int, minimum: int, design: str) -> None:
    """One-line RsmInputError when ``design`` (e.g. "a Box-Behnken design") has too few factors."""
    if n_factors < minimum:
        raise RsmInputError(f"{design} needs at least {minimum} factors")


def check_design_runs(n_runs: int, what: str) -> None:
    """One-line RsmInputError when a design would have more than MAX_DESIGN_RUNS runs."""
    if n_runs > MAX_DESIGN_RUNS:
        shown = f"{n_runs:,}" if n_runs < 10**15 else f"{float(n_runs):.3g}"
        raise RsmInputError(f"{what} would have {shown} runs; at most {MAX_DESIGN_RUNS:,} are made")


def _pydoe():
    import pydoe  # imported on first use: it takes over a second to import

    return pydoe


def full_factorial(levels: list[int]) -> np.ndarray:
    """Coded full factorial: each factor's levels spread evenly over [-1, +1]."""
    check_design_runs(math.prod(int(lv) for lv in levels),
                      f"a full factorial of {', '.join(map(str, sorted(set(levels))))} levels on {len(levels)} factors")
    idx = _pydoe().fullfact(np.asarray(levels))
    return np.column_stack([-1 + 2 * idx[:, j] / (lv - 1) for j, lv in enumerate(levels)])


def fractional_factorial(generator: str) -> np.ndarray:
    """Two-level fractional factorial from a generator string such as ``"a b c abc"``."""
    main = sum(1 for word in generator.split() if len(word.lstrip("+-")) == 1)
    check_design_runs(2 ** main, f"a fractional factorial with {main} main factors")
    return np.asarray(_pydoe().fracfact(generator), dtype=float)


def fractional_factorial_by_resolution(n_factors: int, resolution: int) -> np.ndarray:
    return np.asarray(_pydoe().fracfact_by_res(n_factors, resolution), dtype=float)


def central_composite(n_factors: int, centre_factorial: int, centre_axial: int, alpha: str, face: str) -> np.ndarray:
    check_design_runs(2 ** n_factors + 2 * n_factors + centre_factorial + centre_axial,
                      f"a central composite design of {n_factors} factors")
    return np.asarray(_pydoe().ccdesign(n_factors, center=(centre_factorial, centre_axial), alpha=alpha, face=face),
                      dtype=float)


def box_behnken(n_factors: int, centre: int) -> np.ndarray:
    check_design_runs(2 * n_factors * (n_factors - 1) + centre, f"a Box-Behnken design of {n_factors} factors")
    return np.asarray(_pydoe().bbdesign(n_factors, center=centre), dtype=float)


def centre_run_count(coded) -> int:
    """How many runs of a coded design sit at the centre (every factor at 0)."""
    return int(np.sum(np.all(np.asarray(coded) == 0, axis=1)))


def box_behnken_default_centre(n_factors: int) -> int:
    """The centre runs pydoe's bbdesign adds by default (3 for 3 and 4 factors, 6 for 5 to 7, ...)."""
    return centre_run_count(_pydoe().bbdesign(n_factors))


def central_composite_default_centre(n_factors: int, alpha: str, face: str) -> int:
    """The centre runs pydoe's ccdesign adds by default, in all (4 with the factorial points and
    4 with the axial ones)."""
    return centre_run_count(_pydoe().ccdesign(n_factors, alpha=alpha, face=face))


def blocked_central_composite_default_centre(n_factors: int) -> int:
    """The centre runs per block of pydoe's block_ccdesign by default (those of its axial block)."""
    design, blocks = _pydoe().block_ccdesign(n_factors)
    return centre_run_count(np.asarray(design)[np.asarray(blocks) == 1])


def latin_hypercube(n_factors: int, samples: int, criterion: str | None, seed: int) -> np.ndarray:
    """Coded LHS: pydoe samples on [0, 1], mapped to [-1, +1]."""
    check_design_runs(samples, f"a Latin hypercube of {samples} samples")
    unit = _pydoe().lhs(n_factors, samples=samples, criterion=criterion, seed=np.random.default_rng(seed))
    return 2.0 * np.asarray(unit, dtype=float) - 1.0


def blocked_central_composite(n_factors: int, centre_factorial: int, centre_axial: int):
    """Orthogonally blocked circumscribed CCD: (coded runs, block index 0 factorial / 1 axial).
    pydoe puts the axial points at the alpha that makes the block orthogonal to the quadratic."""
    design, blocks = _pydoe().block_ccdesign(n_factors, center=(centre_factorial, centre_axial))
    return np.asarray(design, dtype=float), np.asarray(blocks, dtype=int)


def definitive_screening(n_factors: int) -> np.ndarray:
    """Definitive screening design (Jones & Nachtsheim 2011): three levels, 2k+1 runs or so."""
    return np.asarray(_pydoe().definitive_screening_design(n_factors), dtype=float)


def grid_candidates(n_factors: int, levels: int) -> np.ndarray:
    """Full-factorial grid of ``levels`` evenly spaced levels per factor over the coded box [-1, 1]."""
    return np.asarray(_pydoe().generate_candidate_set(n_factors, bounds=(-1.0, 1.0), n_levels=levels,
                                                      grid_type="full_factorial"), dtype=float)


def optimal_from_candidates(candidates: np.ndarray, n_points: int, degree: int, criterion: str) -> np.ndarray:
    """pydoe's modified Fedorov exchange (from its sequential start) for a full polynomial of ``degree``;
    runs may repeat a candidate, as exact optimal designs often need."""
    design, _ = _pydoe().optimal_design(candidates, n_points, degree, criterion=criterion, method="modified_fedorov",
                                        replicates=True)
    return np.asarray(design, dtype=float)


def d_efficiency(model_matrix: np.ndarray) -> float:
    """pydoe's D-efficiency in percent: 100 det(X'X / n)^(1/p)."""
    return float(_pydoe().d_efficiency(model_matrix))
