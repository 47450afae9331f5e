"""The paper's tables as shipped with the package (see rsm/data/bao2024/SOURCE.md).

Used for comparisons in tests and reports only, never as a computed result.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path

import pandas as pd

PAPER = "bao2024"


def reference_dir(paper: str = PAPER) -> Path:
    return Path(str(resources.files("rsm") / "data" / paper))


def reference_path(name: str, paper: str = PAPER) -> Path:
    """Path of a reference file, e.g. ``reference_path("table6_runs.csv")``."""
    path = reference_dir(paper) / f"{paper}_{name}"
    if not path.exists():
        raise FileNotFoundError(path)
    return path


def read_table(name: str, paper: str = PAPER, **read_csv_options) -> pd.DataFrame:
    return pd.read_csv(reference_path(name, paper), **read_csv_options)


@dataclass(frozen=True)
class Misprint:
    """One printed figure of the paper that contradicts its own data (PAPER_misprints.csv), named
    as the file names it: ``table`` as the paper ('table7', 'eq13', 'table10'), ``source`` the row
    (an ANOVA source such as 'cor_total', a term such as 'angle_deg^2', 'fit' for the fit
    statistics, 'optimum' for Table 10), ``quantity`` the column."""

    table: str
    response: str
    source: str
    quantity: str
    printed: str
    consistent_value: str
    found_by: str
    explanation: str


@lru_cache(maxsize=None)
def misprints(paper: str = PAPER) -> tuple[Misprint, ...]:
    """Every misprint listed for ``paper``, as written in its misprints file."""
    frame = read_table("misprints.csv", paper, dtype=str, keep_default_na=False)
    return tuple(Misprint(**{k: str(v) for k, v in row.items()}) for row in frame.to_dict("records"))


def find_misprint(table: str, source: str, quantity: str, response: str | None = None,
                  paper: str = PAPER) -> Misprint | None:
    """The listed misprint of ``table`` at row ``source`` and column ``quantity`` (of ``response``;
    None matches any response), or None. The one lookup of the misprints file."""
    for m in misprints(paper):
        if (m.table, m.source, m.quantity) == (table, source, quantity) and response in (None, m.response):
            return m
    return None
