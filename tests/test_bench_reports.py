"""The calibration benches rewrite their reports; the notes written by hand below NOTES_MARKER
(runs made by other commands, earlier sessions' conditions) survive a rerun."""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from calibrate_common import NOTES_MARKER, with_kept_notes  # noqa: E402


def test_a_bench_rewrite_keeps_the_notes_written_by_hand():
    old = f"# rates\n\nold table\n\n{NOTES_MARKER}\n\n## Notes\n\nrun by hand\n"
    assert with_kept_notes("# rates\n\nnew table\n", old) == f"# rates\n\nnew table\n\n{NOTES_MARKER}\n\n## Notes\n\nrun by hand\n"


def test_a_report_without_notes_is_replaced_whole():
    assert with_kept_notes("# rates\n\nnew table\n", "# rates\n\nold table\n") == "# rates\n\nnew table\n"
    assert with_kept_notes("# rates\n", None) == "# rates\n"


def test_both_calibration_reports_carry_the_marker_before_their_notes():
    reports = Path(__file__).resolve().parents[1] / "reports"
    for name in ("calibrate_rates.md", "calibrate_core_rates.md"):
        text = (reports / name).read_text()
        assert text.index(NOTES_MARKER) < text.index("## Notes"), name
