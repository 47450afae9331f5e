"""Figures through matplotlib's object API: a ``Figure`` made and saved without pyplot, so no
backend is chosen or switched (a notebook's stays as it is) and no global figure state is kept.

Plotting functions return the ``Figure``; a command saves it with ``save_figure``.
"""
from __future__ import annotations

from pathlib import Path


def new_figure(**options):
    """A matplotlib ``Figure`` (``figsize``, ``dpi``, ...) that can be saved without pyplot."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(**options)
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig, path: str | Path, dpi: float | None = None) -> Path:
    """Write ``fig`` as a PNG at ``path`` atomically (a temporary file beside it, then renamed)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp.png")
    try:
        fig.savefig(tmp, dpi=dpi or "figure")
        tmp.replace(path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path
