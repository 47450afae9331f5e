"""A population campaign: every design row's apples solved through the store and executors,
then summarised per design row (``rsm run DESIGN.csv --population FILE.toml``)."""
from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass

from ..designs.pydoe_backend import MAX_DESIGN_RUNS
from ..errors import RsmInputError
from ..runs.campaign import CampaignSummary, run_campaign
from ..runs.design import DesignFile
from ..runs.solvers import params_to_dict
from .population import Population, sample_apples
from .summary import SUMMARY_COLUMNS, summarise_point

SAMPLE_COLUMN = "sample"


@dataclass(frozen=True)
class PopulationRuns:
    design: DesignFile                 # the user's design
    apples: tuple                  # per design row: tuple of {parameter: value}, in sample order
    campaign: CampaignSummary      # over the expanded design (row-major: design row, then sample)
    summaries: tuple               # per design row: summarise_point(...)


def check_total_runs(design: DesignFile, samples: int) -> None:
    """One-line RsmInputError when the apples (design rows x samples) would be more runs than a
    design may have: the same bound, so a population cannot bypass it, and checked before any
    draw (``--samples 100000000`` tried to allocate every apple's parameters at once)."""
    rows = len(design.inputs)
    total = rows * samples
    if total > MAX_DESIGN_RUNS:
        shown = f"{total:,}" if total < 10**15 else f"{float(total):.3g}"
        raise RsmInputError(f"--samples {samples:,} x {rows} design rows would be {shown} runs; "
                            f"at most {MAX_DESIGN_RUNS:,} are solved")


def apple_params(population: Population, design: DesignFile, samples: int, seed: int, overrides: dict, loader,
                 explicit=None):
    """Per design row, its apples; and per apple (row-major) the campaign's (overrides, params).

    An apple's draws replace ``overrides`` of the same name that came from a parameter file or a
    setup (they state one apple, e.g. the mean fruit mass; the population varies it), but a name in
    ``explicit`` (the user's ``--param``; default: every override) that the population also draws
    is refused, and so is a design column (``design.parameter_columns``) that it draws, or that
    ``explicit`` sets; a design column's value replaces the file's or setup's for its row. Every
    apple's parameters go through the solver's own loader here, so an impossible draw (e.g. a
    non-positive diameter) is a one-line error before any run starts."""
    explicit = set(overrides if explicit is None else explicit)
    clash = sorted(explicit & set(population.names))
    if clash:
        raise RsmInputError(f"--param {clash[0]} is also drawn by the population {population.path}")
    columns = design.parameter_columns
    drawn_too = [c for c in columns if c in population.names]
    if drawn_too:
        raise RsmInputError(f"design {design.path}: column {drawn_too[0]} is also drawn by the population "
                            f"{population.path}")
    set_too = [c for c in columns if c in explicit]
    if set_too:
        raise RsmInputError(f"--param {set_too[0]} is also a column of the design {design.path}")
    check_total_runs(design, samples)
    apples, row_params = [], []
    for i in range(len(design.inputs)):
        drawn = sample_apples(population, seed, i, samples)
        apples.append(tuple(drawn))
        row = design.parameters[i] if columns else {}
        for j, apple in enumerate(drawn):
            mine = {**overrides, **row, **apple}
            try:
                params = params_to_dict(loader(mine))
            except (ValueError, TypeError) as exc:
                raise RsmInputError(f"population {population.path}: apple {j + 1} of {design.label(i)}: "
                                    f"{str(exc).splitlines()[0]}") from None
            row_params.append((mine, params))
    return tuple(apples), row_params


def expanded_design(design: DesignFile, samples: int) -> DesignFile:
    """One row per apple: each design row repeated ``samples`` times, in row-major order."""
    cells, inputs = [], []
    for c, x in zip(design.cells, design.inputs):
        for j in range(samples):
            cells.append(c + (str(j + 1),))
            inputs.append(x)
    return DesignFile(design.path, design.columns + (SAMPLE_COLUMN,), tuple(cells), tuple(inputs))


def run_population(design: DesignFile, population: Population, samples: int, seed: int, config, store, executor,
                   loader, progress=None, drawn=None) -> PopulationRuns:
    """Solve and summarise; ``drawn`` is apple_params' answer when the caller has it already."""
    apples, row_params = drawn or apple_params(population, design, samples, seed, config.overrides, loader)
    summary = run_campaign(expanded_design(design, samples), config, store, executor, progress, row_params=row_params)
    rows = list(summary.rows)
    per_point = tuple(summarise_point(rows[i * samples:(i + 1) * samples]) for i in range(len(design.inputs)))
    return PopulationRuns(design, apples, summary, per_point)


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return str(value)


def summary_csv(runs: PopulationRuns) -> str:
    """Per design row: its columns as written, then SUMMARY_COLUMNS."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(runs.design.columns + SUMMARY_COLUMNS)
    for cells, s in zip(runs.design.cells, runs.summaries):
        w.writerow(cells + tuple(_cell(s[c]) for c in SUMMARY_COLUMNS))
    return out.getvalue()


def apples_csv(runs: PopulationRuns, names) -> str:
    """Per apple: the design row's columns, the sample index, its drawn parameters and its run."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(runs.design.columns + (SAMPLE_COLUMN, *names, "force_N", "time_s", "status", "reason", "run_key",
                                      "outcome"))
    rows = iter(runs.campaign.rows)
    for cells, apples in zip(runs.design.cells, runs.apples):
        for j, apple in enumerate(apples):
            row = next(rows)
            ok = row["status"] == "ok"
            w.writerow(cells + (str(j + 1), *(repr(apple[n]) for n in names),
                                _cell(row["force_N"]) if ok else "", _cell(row["time_s"]) if ok else "",
                                row["status"], row["reason"] or "", row["run_key"], row.get("outcome") or ""))
    return out.getvalue()
