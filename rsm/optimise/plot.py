"""Contour plot of the overall desirability D over two factors, the others held at the optimum.

Grayscale-safe: a sequential gray colormap plus labelled contour lines, and the solutions drawn
with distinct marker shapes (a star for the best), so nothing depends on colour.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import RsmInputError
from .evaluate import Evaluator
from .result import OptimisationResult

UNITS = {"deg": "deg", "mm_s": "mm/s", "rad_s": "rad/s", "N": "N", "s": "s", "mm": "mm", "Nmm": "N mm"}


def axis_label(name: str) -> str:
    """``pull_mm_s`` -> ``pull (mm/s)``: the unit suffix of a project name becomes a unit."""
    for suffix in sorted(UNITS, key=len, reverse=True):
        if name.endswith("_" + suffix):
            return f"{name[: -len(suffix) - 1].replace('_', ' ')} ({UNITS[suffix]})"
    return name


def choose_factors(names: list[str], spec: str | None, held: dict | None = None) -> tuple[str, str]:
    """The contour plot's two factors: ``spec`` ("A,B") or the first two of ``names`` that no
    equal goal holds (``held``: name -> value)."""
    held = held or {}
    free = [n for n in names if n not in held]
    if len(free) < 2:
        raise RsmInputError("a contour plot needs at least two factors" + (
            f" that no equal goal holds ({', '.join(held)} held)" if held else ""))
    if not spec:
        return free[0], free[1]
    parts = [p.strip() for p in spec.split(",")]
    if len(parts) != 2 or parts[0] == parts[1]:
        raise RsmInputError(f"--plot-factors {spec!r} must name two different factors, e.g. {free[0]},{free[1]}")
    for p in parts:
        if p not in names:
            raise RsmInputError(f"--plot-factors: unknown factor {p!r} (factors: {', '.join(names)})")
        if p in held:
            raise RsmInputError(f"--plot-factors: {p} is held at {held[p]:g} by its equal goal; plot two free "
                                f"factors ({', '.join(free)})")
    return parts[0], parts[1]


def desirability_grid(result: OptimisationResult, fx: str, fy: str, n: int = 121):
    """(x, y, D) over the search bounds of fx and fy, other factors at the best solution; points
    outside the linear constraints are masked (NaN)."""
    problem = result.problem
    ev = Evaluator(problem)
    names = problem.factor_names
    ix, iy = names.index(fx), names.index(fy)
    box = problem.bounds_coded()
    zbest = ev.encode([[result.best.factors[n_] for n_ in names]])[0]
    gx = np.linspace(box[ix, 0], box[ix, 1], n)
    gy = np.linspace(box[iy, 0], box[iy, 1], n)
    ZX, ZY = np.meshgrid(gx, gy)
    Z = np.tile(zbest, (ZX.size, 1))
    Z[:, ix], Z[:, iy] = ZX.ravel(), ZY.ravel()
    D = ev.overall(Z)
    A, b = problem.constraints_coded()
    if A.shape[0]:
        D = np.where(np.all(Z @ A.T <= b + 1e-9, axis=1), D, np.nan)
    X = ev.decode(Z)
    return X[:, ix].reshape(ZX.shape), X[:, iy].reshape(ZX.shape), D.reshape(ZX.shape)


def desirability_figure(result: OptimisationResult, factors: tuple[str, str], max_marked: int = 5):
    """Contours of the overall desirability over two factors, the best solutions marked, as a
    matplotlib Figure (the other factors held at the best solution)."""
    from ..figures import new_figure

    fx, fy = factors
    X, Y, D = desirability_grid(result, fx, fy)
    others = [n for n in result.problem.factor_names if n not in factors]
    fig = new_figure(figsize=(6.4, 6.0), dpi=120)
    ax = fig.subplots()
    levels = np.linspace(0.0, 1.0, 11)
    filled = ax.contourf(X, Y, D, levels=levels, cmap="Greys_r", vmin=0, vmax=1)
    lines = ax.contour(X, Y, D, levels=levels[1:-1], colors="k", linewidths=0.6)
    ax.clabel(lines, fmt="%.1f", fontsize=7)
    fig.colorbar(filled, ax=ax, label="overall desirability D")
    markers = ["*", "o", "s", "^", "D", "v", "P", "X"]
    for i, sol in enumerate(result.solutions[:max_marked]):
        label = f"#{i + 1}: D = {sol.overall:.3f}" + ("" if i == 0 or all(
            abs(sol.factors[n] - result.best.factors[n]) < 1e-9 for n in others) else " (other factors differ)")
        ax.plot(sol.factors[fx], sol.factors[fy], linestyle="none", marker=markers[i % len(markers)],
                markersize=16 if i == 0 else 9, markerfacecolor="white", markeredgecolor="black",
                markeredgewidth=1.4, label=label, clip_on=False, zorder=6 if i == 0 else 5)
    ax.set_xlabel(axis_label(fx))
    ax.set_ylabel(axis_label(fy))
    fixed = result.problem.fixed_factors
    held = ", ".join(f"{axis_label(n)} = {result.best.factors[n]:.4g}" + (" (held)" if n in fixed else "")
                     for n in others)
    as_at = ", as at the best solution" if any(n not in fixed for n in others) else ""
    ax.set_title("Overall desirability D" + (f"\n({held}{as_at})" if held else ""), fontsize=10)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, fontsize=8, frameon=False)
    fig.tight_layout()
    return fig


def plot_desirability(result: OptimisationResult, path: str | Path, factors: tuple[str, str],
                      max_marked: int = 5) -> Path:
    """Write ``desirability_figure`` as a PNG at ``path``."""
    from ..figures import save_figure

    return save_figure(desirability_figure(result, factors, max_marked), path)


def acceptable_limits(goal) -> tuple[float | None, float | None]:
    """The response values a goal accepts (its desirability is above 0): below its upper limit for
    minimize, above its lower for maximize, between them for target and in_range."""
    if goal.kind == "minimize":
        return None, goal.upper
    if goal.kind == "maximize":
        return goal.lower, None
    return goal.lower, goal.upper


def overlay_figure(result: OptimisationResult, factors: tuple[str, str], n: int = 121):
    """Design-Expert's overlay plot (graphical optimisation): over two factors, the other factors
    at the best solution, each response goal's unacceptable region shaded (hatched and grey, one
    hatch per response) with its limit drawn and labelled; what stays white meets every goal."""
    from matplotlib.patches import Rectangle

    from ..figures import new_figure

    problem = result.problem
    ev = Evaluator(problem)
    fx, fy = factors
    names = problem.factor_names
    ix, iy = names.index(fx), names.index(fy)
    box = problem.bounds_coded()
    zbest = ev.encode([[result.best.factors[m] for m in names]])[0]
    ZX, ZY = np.meshgrid(np.linspace(box[ix, 0], box[ix, 1], n), np.linspace(box[iy, 0], box[iy, 1], n))
    Z = np.tile(zbest, (ZX.size, 1))
    Z[:, ix], Z[:, iy] = ZX.ravel(), ZY.ravel()
    V = ev.values(Z)   # each goal's variable (a response, or a response's POE)
    X = ev.decode(Z)
    XX, YY = X[:, ix].reshape(ZX.shape), X[:, iy].reshape(ZX.shape)
    fig = new_figure(figsize=(6.4, 6.0), dpi=120)
    ax = fig.subplots()
    hatches = ["////", "\\\\", "xx", "..", "--", "||"]
    ok = np.ones(ZX.shape, dtype=bool)
    goals = [(i, g) for i, g in enumerate(problem.goals) if not g.on_factor]
    for k, (i, g) in enumerate(goals):
        y = V[:, i].reshape(ZX.shape)
        lo, hi = acceptable_limits(g)
        bad = ((y < lo) if lo is not None else np.zeros_like(ok)) | ((y > hi) if hi is not None else np.zeros_like(ok))
        ok &= ~bad
        if bad.any():
            ax.contourf(XX, YY, bad.astype(float), levels=[0.5, 1.5], colors=["0.82"], alpha=0.55,
                        hatches=[hatches[k % len(hatches)]])
            wanted = " and ".join(t for t in ((f">= {lo:g}" if lo is not None else ""),
                                              (f"<= {hi:g}" if hi is not None else "")) if t)
            ax.add_patch(Rectangle((0, 0), 0, 0, facecolor="0.82", edgecolor="0.3", hatch=hatches[k % len(hatches)],
                                   label=f"{g.name} not {wanted}"))
        for limit in (v for v in (lo, hi) if v is not None):
            if np.nanmin(y) < limit < np.nanmax(y):
                cs = ax.contour(XX, YY, y, levels=[limit], colors="k", linewidths=1.2,
                                linestyles=["-", "--", "-.", ":"][k % 4])
                ax.clabel(cs, fmt={limit: f"{g.name} = {limit:g}"}, fontsize=7)
    A, b = problem.constraints_coded()
    if A.shape[0]:
        inside = np.all(Z @ A.T <= b + 1e-9, axis=1).reshape(ZX.shape)
        ax.contourf(XX, YY, (~inside).astype(float), levels=[0.5, 1.5], colors=["0.45"], alpha=0.6)
        ok &= inside
    ax.plot(result.best.factors[fx], result.best.factors[fy], "*", ms=16, mfc="white", mec="black", mew=1.4,
            label=f"best solution, D = {result.best.overall:.3f}", zorder=6, clip_on=False)
    ax.set_xlabel(axis_label(fx))
    ax.set_ylabel(axis_label(fy))
    others = [m for m in names if m not in factors]
    held = ", ".join(f"{axis_label(m)} = {result.best.factors[m]:.4g}" for m in others)
    share = 100.0 * ok.mean()
    ax.set_title(f"Overlay: where every goal is met (white, {share:.0f}% of the plotted region)"
                 + (f"\n({held}, as at the best solution)" if held else ""), fontsize=9)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize=8, frameon=False)
    fig.tight_layout()
    return fig, share


def plot_overlay(result: OptimisationResult, path: str | Path, factors: tuple[str, str]) -> tuple[Path, float]:
    """Write ``overlay_figure`` as a PNG at ``path``; returns the path and the white share (%)."""
    from ..figures import save_figure

    fig, share = overlay_figure(result, factors)
    return save_figure(fig, path), share
