"""A report section is one module in rsm/report/sections/: a new file there, and nothing else, puts
a new section into the HTML and Markdown report (issue 16, acceptance 2)."""
from __future__ import annotations

import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import rsm.report.sections as sections
from rsm.errors import ExtensionError
from rsm.report import build_report, load_study, render_html, render_markdown
from test_report import SECTIONS, make_study

THROWAWAY = textwrap.dedent('''
    """A throwaway section written by the test: the number of runs in the results."""
    from rsm.report.blocks import Cell, Paragraph, Section, Table

    ORDER = 55


    def build(study):
        n = 0 if study.files.results is None else len(study.files.results.frame)
        table = Table("Throwaway runs count", ("what", "value"), ((Cell("runs"), Cell(str(n), "num")),),
                      key="throwaway-count")
        return Section("throwaway", "A throwaway section", (Paragraph("Written by one new file."), table))
''')


@pytest.fixture()
def extra_section_dir(tmp_path, monkeypatch):
    """A folder appended to the sections package's search path, holding one new section file."""
    folder = tmp_path / "more_sections"
    folder.mkdir()
    (folder / "throwaway.py").write_text(THROWAWAY)
    monkeypatch.setattr(sections, "__path__", list(sections.__path__) + [str(folder)])
    yield folder
    sys.modules.pop("rsm.report.sections.throwaway", None)


def test_the_registry_lists_the_shipped_sections_in_report_order():
    assert [m.__name__.rsplit(".", 1)[-1] for m in sections.registry()] == list(SECTIONS)


def test_a_section_in_one_new_file_is_rendered_in_html_and_markdown(tmp_path, extra_section_dir):
    study = make_study(tmp_path / "study")
    report = build_report(load_study(study), figures=False)
    keys = [s.key for s in report.sections]
    assert keys == list(SECTIONS[:5]) + ["throwaway"] + list(SECTIONS[5:])  # ORDER 55: after diagnostics
    html, md = render_html(report), render_markdown(report)
    assert 'data-section="throwaway"' in html and 'data-table="throwaway-count"' in html
    assert "<td class=\"num\">36</td>" in html
    assert "## 6. A throwaway section" in md and "### Throwaway runs count" in md
    assert re.search(r"\|\s*runs\s*\|\s*36\s*\|", md)
    assert report.warnings == ()


def test_a_section_module_without_build_is_refused_in_one_line_naming_its_file(extra_section_dir):
    (extra_section_dir / "broken_section.py").write_text("ORDER = 1\n")
    try:
        with pytest.raises(ExtensionError) as err:
            sections.registry()
        assert str(err.value) == f"report section {extra_section_dir / 'broken_section.py'} defines no build(study) -> Section"
    finally:
        sys.modules.pop("rsm.report.sections.broken_section", None)


def test_rsm_report_tells_a_broken_section_in_one_line_and_exit_2_not_a_traceback(tmp_path, extra_section_dir):
    (extra_section_dir / "unordered_section.py").write_text(THROWAWAY.replace("ORDER = 55", "ORDER = '55'"))
    study = make_study(tmp_path / "study")
    code = ("import sys, rsm.report.sections as s; s.__path__.append(sys.argv[1]); from rsm.cli import main; "
            "sys.exit(main(['report', '--study', sys.argv[2], '--no-figures']))")
    res = subprocess.run([sys.executable, "-c", code, str(extra_section_dir), str(study)], capture_output=True,
                         text=True, cwd=Path(sections.__file__).parents[3])
    assert res.returncode == 2
    assert res.stderr.splitlines() == [f"rsm report: error: report section {extra_section_dir / 'unordered_section.py'} "
                                       "defines no ORDER (a number: its place in the report)"]
    assert not (study / "reports" / "index.html").exists()


def test_a_section_whose_build_returns_no_section_is_left_out_with_a_note(tmp_path, extra_section_dir):
    (extra_section_dir / "dict_section.py").write_text("ORDER = 56\n\n\ndef build(study):\n    return {'key': 'x'}\n")
    try:
        report = build_report(load_study(make_study(tmp_path / "study")), figures=False)
    finally:
        sys.modules.pop("rsm.report.sections.dict_section", None)
    assert "x" not in [s.key for s in report.sections] and "throwaway" in [s.key for s in report.sections]
    assert [w for w in report.warnings if "dict_section" in w] == [
        f"section dict_section: could not be built ({extra_section_dir / 'dict_section.py'}: build returned dict, "
        "not a Section)"]


def test_the_retention_region_is_described_from_the_design_record():
    from rsm.report.sections.retention import _region_text
    text = _region_text({"factors": [{"name": "angle_deg", "low": 0.0, "high": 90.0},
                                     {"name": "pull_mm_s", "low": 2.5, "high": 10.0}],
                         "constraints": ["3.14*pull_mm_s + 10*twist_rad_s >= 15.7"]})
    assert text == "angle (°) 0–90, pull (mm/s) 2.5–10 with `3.14*pull_mm_s + 10*twist_rad_s >= 15.7`"
    assert _region_text({}) == "the design's region"


def test_a_section_whose_key_is_taken_is_refused_naming_both_modules(tmp_path, extra_section_dir):
    (extra_section_dir / "twin_section.py").write_text(THROWAWAY.replace('"throwaway-count"', '"twin-count"'))
    try:
        with pytest.raises(ExtensionError, match=r"throwaway and rsm\.report\.sections\.twin_section both have the key "
                                            r"'throwaway'"):
            build_report(load_study(make_study(tmp_path / "study")), figures=False)
    finally:
        sys.modules.pop("rsm.report.sections.twin_section", None)
