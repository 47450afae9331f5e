"""What the two calibration benchmarks share: the rate text with its interval, and the report's end."""
from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def rate(k: int, n: int) -> str:
    """``k/n = rate [low, high]`` with the Clopper-Pearson 95% interval (``0/0`` when n = 0)."""
    from rsm.diagnose.simulate import clopper_pearson

    if n == 0:
        return "0/0"
    lo, hi = clopper_pearson(k, n)
    return f"{k}/{n} = {k / n:.2f} [{lo:.2f}, {hi:.2f}]"


# Where a report's hand-kept part begins: the notes on runs made by hand (reruns, other groupings)
# that a rerun of the bench must not lose. Everything from this line on is kept when it rewrites the file.
NOTES_MARKER = "<!-- Written by hand from here on; the bench keeps it when it rewrites this file. -->"


def with_kept_notes(generated: str, old: str | None) -> str:
    """``generated`` followed by the hand-kept part of ``old`` (from NOTES_MARKER on), if it has one."""
    if old is None or NOTES_MARKER not in old or NOTES_MARKER in generated:
        return generated
    return generated + "\n" + old[old.index(NOTES_MARKER):]


def write_report(lines: list, name: str, echo: bool = True) -> Path:
    """Write ``lines`` to reports/NAME, keeping the file's hand-kept notes (and print them when ``echo``)."""
    text = "\n".join(lines) + "\n"
    out = ROOT / "reports" / name
    out.parent.mkdir(exist_ok=True)
    out.write_text(with_kept_notes(text, out.read_text() if out.exists() else None))
    if echo:
        print(text)
    return out
