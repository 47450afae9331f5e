"""Populations of apples: solver parameters drawn from declared distributions, and what the
runs of a population at one picking posture add up to (retention with its interval).

- ``distributions``: the registry of distribution kinds (one module each).
- ``population``: reading a population TOML and drawing apples, seeded per (design point, parameter).
- ``summary``: per design point, retention rate with a Wilson interval, force and time statistics
  and the share of each outcome.
"""
from .population import Population, read_population, sample_apples  # noqa: F401
from .summary import OUTCOME_COLUMNS, summarise_point  # noqa: F401
