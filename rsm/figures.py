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


SOFTWARE = "rsm"  # the PNG's Software text: how a rerun tells a figure of ours from a user's image


def save_figure(fig, path: str | Path, dpi: float | None = None) -> Path:
    """Write ``fig`` as a PNG at ``path`` atomically (a temporary file beside it, then renamed)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp.png")
    try:
        fig.savefig(tmp, dpi=dpi or "figure", metadata={"Software": SOFTWARE})
        tmp.replace(path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def written_by_rsm(path: str | Path) -> bool:
    """True when ``path`` is a PNG that ``save_figure`` wrote (its Software text says so)."""
    from PIL import Image  # Pillow: matplotlib's own dependency

    try:
        with Image.open(path) as image:
            return image.info.get("Software") == SOFTWARE
    except (OSError, ValueError):  # not an image (PIL's UnidentifiedImageError is an OSError)
        return False
