"""`make demo` gives the same numbers in every table as before issue 16's refactor (acceptance 1).

tests/data/demo_baseline/expected/ holds the Markdown and CSV tables that main at db2f33f wrote for
the demo's study (made by ``python tests/demo_tables.py OUT`` on that code; the solver's outputs it
started from are in ../inputs/, as `make demo` made them). Here the same steps run with this code,
and every table is compared: the same tables under the same headings, and the same numbers, in the
same order, as written.
"""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from demo_tables import INPUTS, MACHINE_TABLES, build_demo_study, markdown_tables, numbers

EXPECTED = Path(__file__).parent / "data" / "demo_baseline" / "expected"
MARKDOWN = sorted(p.name for p in EXPECTED.glob("*.md") if p.name != "solver_validation.md")
CSV = sorted(p.name for p in EXPECTED.glob("*.csv") if p.name != "solver_validation.csv")


@pytest.fixture(scope="module")
def rebuilt(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("demo")
    build_demo_study(root)
    return root / "reports"


def _same_tables(expected_text: str, actual_text: str, skip=()) -> None:
    want, got = markdown_tables(expected_text), markdown_tables(actual_text)
    want = {k: v for k, v in want.items() if k not in skip}
    got = {k: v for k, v in got.items() if k not in skip}
    assert list(got) == list(want), "the same tables under the same headings, in the same order"
    for heading, rows in want.items():
        assert len(got[heading]) == len(rows), f"{heading}: row count"
        assert numbers(got[heading]) == numbers(rows), f"{heading}: numbers differ"


def test_the_baseline_has_every_markdown_file_of_the_demo():
    assert MARKDOWN == ["diagnose.md", "fit.md", "index.md", "optimise.md", "paper_fit.md",
                        "paper_fit_vs_bao2024.md", "paper_optimise.md"]
    assert sum(len(markdown_tables((EXPECTED / n).read_text())) for n in MARKDOWN) > 60


@pytest.mark.parametrize("name", MARKDOWN)
def test_every_markdown_table_has_the_numbers_it_had_before(rebuilt, name):
    skip = MACHINE_TABLES if name == "index.md" else ()
    _same_tables((EXPECTED / name).read_text(), (rebuilt / name).read_text(), skip)


@pytest.mark.parametrize("name", CSV)
def test_every_csv_table_is_as_before(rebuilt, name):
    assert (rebuilt / name).read_text() == (EXPECTED / name).read_text()


def test_the_solver_validation_tables_are_as_before():
    from rsm.validation.solver import markdown, table_csv
    report = json.loads((INPUTS / "reports" / "solver_validation.json").read_text())
    _same_tables((EXPECTED / "solver_validation.md").read_text(), markdown(report))
    assert table_csv(report) == (EXPECTED / "solver_validation.csv").read_text()


def test_the_comparison_sees_a_changed_number():
    text = (EXPECTED / "fit.md").read_text()
    heading, rows = next((h, r) for h, r in markdown_tables(text).items() if numbers(r))
    first = numbers(rows)[0]
    changed = text.replace(f" {first} ", f" {first}1 ", 1)
    with pytest.raises(AssertionError):
        _same_tables(text, changed)
