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


def write_report(lines: list, name: str, echo: bool = True) -> Path:
    """Write ``lines`` to reports/NAME (and print them when ``echo``)."""
    text = "\n".join(lines) + "\n"
    out = ROOT / "reports" / name
    out.parent.mkdir(exist_ok=True)
    out.write_text(text)
    if echo:
        print(text)
    return out
