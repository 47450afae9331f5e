"""`make demo` gives the same numbers in every table as before issue 16's refactor (acceptance 1).

tests/data/demo_baseline/expected/ holds the Markdown and CSV tables that main at db2f33f wrote for
the demo's study (made by ``python tests/demo_tables.py OUT`` on that code; the solver's outputs it
started from are in ../inputs/, as `make demo` made them). Here the same steps run with this code,
and every table is compared: the same tables under the same headings, the same numbers, in the same
order, as written, and the same cells marked † (the paper's misprints).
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
        assert [sum("†" in c for c in r) for r in got[heading]] == [sum("†" in c for c in r) for r in rows], \
            f"{heading}: the misprint marks moved"


def test_the_baseline_has_every_markdown_file_of_the_demo():
    assert MARKDOWN == ["diagnose.md", "fit.md", "index.md", "optimise.md", "paper_fit.md",
                        "paper_fit_vs_bao2024.md", "paper_optimise.md"]
    assert sum(len(markdown_tables((EXPECTED / n).read_text())) for n in MARKDOWN) > 60


@pytest.mark.parametrize("name", MARKDOWN)
def test_every_markdown_table_has_the_numbers_it_had_before(rebuilt, name):
    skip = MACHINE_TABLES if name == "index.md" else ()
    _same_tables((EXPECTED / name).read_text(), (rebuilt / name).read_text(), skip)


def _csv_cells(text: str) -> list[list[str]]:
    return [line.split(",") for line in text.splitlines()]


def _same_number(want: str, got: str, rel: float, absolute: float = 0.0) -> bool:
    try:
        a, b = float(want), float(got)
    except ValueError:
        return want == got
    return a == b or abs(a - b) <= max(rel * max(abs(a), abs(b)), absolute)


@pytest.mark.parametrize("name", CSV)
def test_every_csv_table_is_as_before(rebuilt, name):
    """Every cell as written, but a number may differ in its 10th significant digit: the CSVs
    write 10 digits, and the baseline's last digit depends on which OpenBLAS kernels the machine
    runs (measured: with OPENBLAS_CORETYPE=SkylakeX, the baseline's machine, every file is
    identical as text; the Zen and Haswell kernels flip the 10th digit of one p-value of
    paper_fit_vs_bao2024.csv, 3.673773986e-06 against ...987e-06). A `relative_difference` cell is
    (ours - printed) / printed, where ours and printed agree to 6 digits: its round-off is that of
    `ours` times |ours / (ours - printed)| (e.g. 4.976243535e-07 against ...522e-07 for an
    Adeq Precision of 14.44910719 against 14.4491), so it is compared to 1e-12 absolute.
    Text cells must be identical."""
    want, got = _csv_cells((EXPECTED / name).read_text()), _csv_cells((rebuilt / name).read_text())
    assert [len(r) for r in got] == [len(r) for r in want], "the same rows and columns"
    assert got[0] == want[0], "the same columns"
    cancel = {j for j, c in enumerate(want[0]) if c == "relative_difference"}
    differ = [(i, j, w, g) for i, (rw, rg) in enumerate(zip(want, got)) for j, (w, g) in enumerate(zip(rw, rg))
              if not _same_number(w, g, rel=1e-9, absolute=1e-12 if j in cancel else 0.0)]
    assert not differ, f"cells differ (row, column, before, now): {differ[:5]}"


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
