"""Reading and checking the data a fit needs: every problem is one clear RsmInputError."""
from __future__ import annotations

import difflib
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import RsmInputError
from ..factors import Factor, read_sidecar
from ..io import cell_text, read_csv_table


def read_csv(path: str | Path) -> pd.DataFrame:
    """The data CSV (see ``rsm.io.read_csv_table``: a folder, bad encoding, a repeated column
    name or a header without rows is a one-line error)."""
    return read_csv_table(path, "data file")


def require_columns(df: pd.DataFrame, names: list[str], what: str = "column") -> None:
    for name in names:
        if name not in df.columns:
            close = difflib.get_close_matches(name, [str(c) for c in df.columns], n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else f" (columns: {', '.join(map(str, df.columns))})"
            if len(df.columns) == 1 and any(sep in str(df.columns[0]) for sep in ";\t"):
                # a European spreadsheet's CSV (";") or a tab-separated file read as one column
                hint = " (the file has one column whose name holds ';' or tabs: save it as comma-separated CSV)"
            raise RsmInputError(f"{what} {name!r} is not in the data{hint}")


def numeric_column(df: pd.DataFrame, name: str) -> np.ndarray:
    """The column as floats; a non-numeric, empty or NaN cell is named by its row (1-based, as in the file)."""
    values = pd.to_numeric(df[name], errors="coerce")
    bad = values.isna() | ~np.isfinite(values.to_numpy(dtype=float, na_value=np.nan))
    if bad.any():
        row = int(np.flatnonzero(bad.to_numpy())[0])
        raise RsmInputError(f"column {name!r} row {row + 1}: {cell_text(df[name].iloc[row])} is not a finite number")
    return values.to_numpy(dtype=float)


# The largest magnitude whose square, summed over a few thousand runs, stays finite in float64
# (sqrt(1.8e308 / 1e4) ~ 1e152): beyond it sums of squares overflow and every statistic is inf.
MAX_RESPONSE_MAGNITUDE = 1e150
# A response whose spread is this small beside its size varies by round-off: the least-squares
# solve's own error (~1e-14 of the values times the design's condition) would be most of its
# variation, and the sums of squares come out inconsistent (residual above total).
MIN_RELATIVE_VARIATION = 1e-12


def check_response(y: np.ndarray, name: str) -> None:
    """A response the least-squares statistics can work with: it varies, and its squares are finite."""
    big = float(np.max(np.abs(y))) if len(y) else 0.0
    if big > MAX_RESPONSE_MAGNITUDE:
        raise RsmInputError(f"response {name!r} reaches {big:.3g}, too large to square in floating point "
                            f"(at most {MAX_RESPONSE_MAGNITUDE:g}); rescale it")
    with np.errstate(all="ignore"):
        ss = float(np.sum((y - y.mean()) ** 2)) if len(y) else 0.0
    if not ss > 0:
        value = f" (all runs at {y[0]:g})" if len(y) and np.ptp(y) == 0 else " (its variation underflows)"
        raise RsmInputError(f"response {name!r} has no variation{value}; there is nothing to fit")
    spread = float(np.ptp(y))
    if spread <= MIN_RELATIVE_VARIATION * big:
        raise RsmInputError(f"response {name!r} varies only in its last digits (from {float(y.min())!r} to {float(y.max())!r}, "
                            f"{spread / big:.1e} of its size, at most {MIN_RELATIVE_VARIATION:g} is round-off); "
                            f"there is nothing to fit")


def resolve_factors(df: pd.DataFrame, names: list[str], ranges: dict[str, Factor],
                    data_path: str | Path | None = None) -> list[Factor]:
    """Factor ranges for coding, by priority: ``--range``, the design sidecar, the data's min and max."""
    sidecar = {f.name: f for f in (read_sidecar(data_path) or [])} if data_path else {}
    unknown = set(ranges) - set(names)
    if unknown:
        raise RsmInputError(f"--range names {', '.join(sorted(unknown))}, which is not among --factors")
    factors = []
    for name in names:
        if name in ranges:
            factors.append(ranges[name])
        elif name in sidecar:
            factors.append(sidecar[name])
        else:
            x = numeric_column(df, name)
            if x.min() == x.max():
                raise RsmInputError(f"factor {name!r} never varies (all runs at {x.min():g}); drop it or give --range")
            factors.append(Factor(name, float(x.min()), float(x.max())))
    return factors


def as_factors(df: pd.DataFrame, factors) -> list[Factor]:
    """``factors`` for the Python API (``fit_models``, ``build_diagnosis_problem``): each a Factor
    (its range in actual units codes it to [-1, +1]) or a column name, coded over the data's min and
    max as ``rsm fit`` does without a sidecar or ``--range``. Anything else is a TypeError that says so
    (it was ``'str' object has no attribute 'name'`` for a name)."""
    if isinstance(factors, (str, Factor)):
        factors = [factors]
    out = []
    for item in factors:
        if isinstance(item, Factor):
            out.append(item)
        elif isinstance(item, str):
            require_columns(df, [item], "factor")
            out.extend(resolve_factors(df, [item], {}))
        else:
            raise TypeError(f"a factor is an rsm.factors.Factor (name, low, high) or a column name, not {item!r}")
    return out


# A run this many half-ranges outside its factor's coding range means the range does not belong to
# the data (a --range or sidecar typed in other units); its powers would swamp or overflow the fit.
MAX_CODED_MAGNITUDE = 1e6


def check_coded(factor: Factor, x: np.ndarray) -> None:
    """One-line error when a factor's values lie absurdly far outside its coding range."""
    with np.errstate(all="ignore"):
        z = np.abs(factor.code(x))
    worst = int(np.argmax(z))
    if not z[worst] <= MAX_CODED_MAGNITUDE:
        raise RsmInputError(f"factor {factor.name!r} row {worst + 1}: {x[worst]:g} lies far outside its coding range "
                            f"{factor.low:g}:{factor.high:g} (more than {MAX_CODED_MAGNITUDE:g} half-ranges away); "
                            f"check --range or the sidecar")


def design_arrays(df: pd.DataFrame, factors: list[Factor], response: str) -> tuple[np.ndarray, np.ndarray]:
    """(x_actual of shape (n, k), y) after checking every value."""
    require_columns(df, [f.name for f in factors], "factor")
    require_columns(df, [response], "response")
    x = np.column_stack([numeric_column(df, f.name) for f in factors])
    for j, f in enumerate(factors):
        if np.ptp(x[:, j]) == 0:
            raise RsmInputError(f"factor {f.name!r} never varies (all runs at {x[0, j]:g}); it cannot be fitted")
        check_coded(f, x[:, j])
    y = numeric_column(df, response)
    check_response(y, response)
    return x, y


def run_numbers(rows: pd.DataFrame) -> np.ndarray:
    """The runs' numbers: the ``run`` column of rsm run's results when it holds integers, else
    the row's position in the file (1-based)."""
    if "run" in rows.columns:
        run = pd.to_numeric(rows["run"], errors="coerce")
        if run.notna().all() and (run == run.round()).all():
            return run.astype(int).to_numpy()
    return rows.index.to_numpy() + 1


def finished_runs(df: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(runs to fit, runs left out): results from ``rsm run`` carry a ``status`` column, and only
    ``ok`` runs have responses; failed or unseparated runs are left out of the fit, not imputed."""
    if "status" not in df.columns:
        return df, df.iloc[0:0]
    ok = df["status"].astype(str) == "ok"
    return df[ok].reset_index(drop=True), df[~ok]
