"""Residual plots (PNG): residuals of the base model (grey) and the final model (colour) against
each factor, the fitted value, the run order and each unmodelled column."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .core import DiagnosisProblem
from .result import Diagnosis


def residual_panels(problem: DiagnosisProblem, factor_values: np.ndarray) -> list[tuple[str, np.ndarray]]:
    """(axis label, values) for every panel but the fitted-value one."""
    panels = [(name, factor_values[:, j]) for j, name in enumerate(problem.factor_names)]
    if problem.order is not None:
        panels.append(("run order", problem.order))
    for name, v in problem.extra.items():
        panels.append((name, v))
    return panels


def plot_residuals(problem: DiagnosisProblem, diag: Diagnosis, factor_values: np.ndarray, path: str | Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    rb, ra = np.asarray(diag.residuals_before), np.asarray(diag.residuals_after)
    changed = bool(diag.effects)
    panels = [("fitted value (base)", np.asarray(diag.fitted_before))] + residual_panels(problem, factor_values)
    ncol = min(3, len(panels))
    nrow = int(np.ceil(len(panels) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.2 * nrow), squeeze=False)
    for ax, (label, v) in zip(axes.flat, panels):
        v = np.asarray(v)
        if v.dtype.kind in "biuf":
            xs = v.astype(float)
            ax.set_xlabel(label)
        else:
            levels = sorted(set(map(str, v)))
            xs = np.array([levels.index(str(s)) for s in v], dtype=float)
            ax.set_xticks(range(len(levels)), levels)
            ax.set_xlabel(f"{label} (levels)")
        ax.axhline(0, color="k", lw=0.8)
        ax.scatter(xs, rb, s=18, c="0.6", label="base")
        if changed:
            ax.scatter(xs, ra, s=18, c="tab:red", marker="x", label="final")
        ax.set_ylabel(f"residual ({diag.response})")
    for ax in list(axes.flat)[len(panels):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=8)
    title = f"{diag.response}: residuals of the base model" + (" and after adding " + ", ".join(
        e.label for e in diag.effects) if changed else "")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)
    return path
