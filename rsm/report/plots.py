"""The report's figures, drawn with matplotlib's object API (no pyplot state, no display).

Every function takes plain arrays and returns PNG bytes. Figures are labelled with units and
stay readable in grayscale: series differ by marker and line style, not by colour alone, and
filled contours carry labelled contour lines.
"""
from __future__ import annotations

import io

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from scipy import stats

DPI = 110
CMAP = "viridis"   # lightness rises monotonically, so it reads in grayscale too


def to_png(fig: Figure, dpi: int = DPI) -> bytes:
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def _legible(labels) -> None:
    """Contour labels on a pale box, readable on dark fills and in grayscale print."""
    for t in labels:
        t.set_bbox(dict(facecolor="white", edgecolor="none", alpha=0.75, pad=0.6))


# --------------------------------------------------------------------------- residual diagnostics
def _normal_quantiles(n: int) -> np.ndarray:
    # Blom's plotting positions, as used for normal probability plots of residuals.
    return stats.norm.ppf((np.arange(1, n + 1) - 0.375) / (n + 0.25))


def residual_diagnostics(run: np.ndarray, actual: np.ndarray, predicted: np.ndarray, ext_student: np.ndarray,
                         cooks: np.ndarray, response_label: str, title: str, box_cox: dict | None = None,
                         bc_curve: tuple[np.ndarray, np.ndarray] | None = None) -> bytes:
    """Six panels: normal probability of externally studentized residuals, residuals vs predicted,
    residuals vs run order, predicted vs actual, Box–Cox, Cook's distance."""
    fig = Figure(figsize=(12, 7.2))
    axes = fig.subplots(2, 3)
    n = len(ext_student)
    ok = np.isfinite(ext_student)
    ax = axes[0, 0]
    r_sorted = np.sort(ext_student[ok])
    qn = _normal_quantiles(len(r_sorted))
    ax.plot(r_sorted, qn, "o", mfc="none", mec="black", ms=5)
    if len(r_sorted) > 2:
        ax.plot([qn[0], qn[-1]], [qn[0], qn[-1]], "k--", lw=1, label="normal line")
    ticks = np.array([1, 5, 20, 50, 80, 95, 99])
    ax.set_yticks(stats.norm.ppf(ticks / 100))
    ax.set_yticklabels([f"{t}" for t in ticks])
    ax.set_xlabel("externally studentized residual (–)")
    ax.set_ylabel("normal probability (%)")
    ax.set_title("Normal plot of residuals")
    ax.legend(loc="upper left", fontsize=8)

    def limits(ax):
        lim = max(3.5, float(np.nanmax(np.abs(ext_student))) * 1.1 if ok.any() else 3.5)
        for v in (-3, 3):
            ax.axhline(v, color="black", ls=":", lw=1)
        ax.axhline(0, color="black", lw=0.6)
        ax.set_ylim(-lim, lim)

    ax = axes[0, 1]
    ax.plot(predicted, ext_student, "s", mfc="none", mec="black", ms=5)
    limits(ax)
    ax.set_xlabel(f"predicted {response_label}")
    ax.set_ylabel("externally studentized residual (–)")
    ax.set_title("Residuals vs predicted (dotted: ±3)")

    ax = axes[0, 2]
    order = np.argsort(run)
    ax.plot(run[order], ext_student[order], "-^", color="black", mfc="white", ms=5, lw=0.8)
    limits(ax)
    ax.set_xlabel("run order (–)")
    ax.set_ylabel("externally studentized residual (–)")
    ax.set_title("Residuals vs run order")

    ax = axes[1, 0]
    ax.plot(actual, predicted, "o", color="black", ms=4)
    lo = float(np.nanmin([np.nanmin(actual), np.nanmin(predicted)]))
    hi = float(np.nanmax([np.nanmax(actual), np.nanmax(predicted)]))
    ax.plot([lo, hi], [lo, hi], "k--", lw=1, label="predicted = actual")
    ax.set_xlabel(f"actual {response_label}")
    ax.set_ylabel(f"predicted {response_label}")
    ax.set_title("Predicted vs actual")
    ax.legend(loc="upper left", fontsize=8)

    ax = axes[1, 1]
    bc = box_cox or {}
    if bc_curve is not None:
        ax.plot(bc_curve[0], bc_curve[1], "k-", lw=1.2, label="ln(residual SS)")
    styles = (("lambda_best", "-", "best λ"), ("ci_low", "--", "95% CI"), ("ci_high", "--", None),
              ("lambda_current", ":", "current λ"))
    drew = False
    for key, ls, lbl in styles:
        v = bc.get(key)
        if isinstance(v, (int, float)) and np.isfinite(v):
            ax.axvline(float(v), color="black", ls=ls, lw=1.2 if key == "lambda_best" else 1, label=lbl)
            drew = True
    if bc_curve is None and not drew:
        ax.text(0.5, 0.5, "no Box–Cox data in the fit file", ha="center", va="center", transform=ax.transAxes)
    ax.set_xlabel("λ (–)")
    ax.set_ylabel("ln(residual SS)")
    rec = bc.get("recommendation")
    ax.set_title("Box–Cox" + (f": {rec}" if isinstance(rec, str) and len(rec) < 40 else ""))
    if drew or bc_curve is not None:
        ax.legend(loc="upper center", fontsize=8)

    ax = axes[1, 2]
    markerline, stemlines, baseline = ax.stem(run, cooks, linefmt="k-", markerfmt="ko", basefmt="k-")
    markerline.set_markersize(4)
    if n:
        ax.axhline(4.0 / n, color="black", ls="--", lw=1, label=f"4/n = {4.0 / n:.3f}")
        ax.legend(loc="upper right", fontsize=8)
    ax.set_xlabel("run order (–)")
    ax.set_ylabel("Cook's distance (–)")
    ax.set_title("Cook's distance")
    fig.suptitle(title)
    fig.tight_layout()
    return to_png(fig)


# --------------------------------------------------------------------------- response surfaces
def response_surfaces(predict, grid_axes: list[tuple[str, str, np.ndarray, np.ndarray]], response_label: str,
                      titles: list[str], suptitle: str, points: list[tuple[np.ndarray, np.ndarray]] | None = None
                      ) -> bytes:
    """For each pair of factors a 3-D surface (top) and a labelled contour map (bottom).

    ``grid_axes[k] = (x_label, y_label, xs, ys)``; ``predict(k, XX, YY)`` returns the response on
    that grid. ``points[k]`` (optional) marks design points on the contour map."""
    k = len(grid_axes)
    # At most three pairs side by side (four factors have six pairs: a row of six was too small to
    # read); more wrap into further surface-over-contour rows.
    cols = min(k, 3)
    bands = -(-k // cols)
    fig = Figure(figsize=(5.0 * cols, 9.0 * bands))
    for i, (xl, yl, xs, ys) in enumerate(grid_axes):
        XX, YY = np.meshgrid(xs, ys)
        ZZ = predict(i, XX, YY)
        band, col = divmod(i, cols)
        top = 2 * band * cols + col + 1       # subplot index of this pair's surface; its contour is below it
        ax3 = fig.add_subplot(2 * bands, cols, top, projection="3d")
        ax3.plot_surface(XX, YY, ZZ, cmap=CMAP, edgecolor="black", linewidth=0.15, rstride=2, cstride=2, alpha=0.95)
        ax3.set_xlabel(xl, fontsize=8)
        ax3.set_ylabel(yl, fontsize=8)
        ax3.set_zlabel(response_label, fontsize=8)
        ax3.tick_params(labelsize=7)
        ax3.set_title(titles[i], fontsize=9)
        ax = fig.add_subplot(2 * bands, cols, top + cols)
        cf = ax.contourf(XX, YY, ZZ, levels=12, cmap=CMAP)
        cs = ax.contour(XX, YY, ZZ, levels=cf.levels, colors="black", linewidths=0.6)
        _legible(ax.clabel(cs, fmt="%.3g", fontsize=8))
        if points and points[i] is not None:
            ax.plot(points[i][0], points[i][1], "o", mfc="white", mec="black", ms=4, label="design points")
            ax.legend(loc="upper right", fontsize=7)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        fig.colorbar(cf, ax=ax, label=response_label)
    fig.suptitle(suptitle)
    # a taller figure leaves the title less of its height: keep the top band's titles clear of it
    fig.tight_layout(rect=None if bands == 1 else (0, 0, 1, 1 - 0.35 / fig.get_figheight()))
    return to_png(fig, dpi=85)


# --------------------------------------------------------------------------- perturbation
LINE_STYLES = ("-", "--", "-.", ":")
MARKERS = ("o", "s", "^", "D", "v", "P")


def perturbation(curves: list[tuple[str, np.ndarray, np.ndarray]], response_label: str, title: str) -> bytes:
    """Design-Expert's perturbation plot: the response against each factor's deviation from a
    reference point in coded units (-1 ... +1 over its range), the others held there. ``curves``:
    (factor label, coded deviations, response). A steep line is a factor the response is sensitive
    to there, a curved one a factor with curvature."""
    fig = Figure(figsize=(6.4, 4.6))
    ax = fig.add_subplot(1, 1, 1)
    for i, (lbl, dev, y) in enumerate(curves):
        ax.plot(dev, y, LINE_STYLES[i % len(LINE_STYLES)], marker=MARKERS[i % len(MARKERS)], markevery=8,
                color="black", lw=1.3, ms=5, mfc="white", label=lbl)
    ax.axvline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("deviation from the reference point (coded units)")
    ax.set_ylabel(response_label)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return to_png(fig)


# --------------------------------------------------------------------------- force–angle curves
def force_angle_curves(curves: list[dict], paper_points: list[dict]) -> bytes:
    """Force and torque against angle.

    ``curves``: [{label, angle_deg, force_N, torque_Nmm (optional)}] — our solver;
    ``paper_points``: [{label, angle_deg, value, quantity ('force'|'torque'), lo/hi (optional range),
    angle_lo/angle_hi (optional range of angles)}] — the paper's values."""
    fig = Figure(figsize=(12, 6.4))
    ax_f, ax_t = fig.subplots(1, 2)
    line_styles = ["-o", "--s", "-.^", ":D"]
    for i, c in enumerate(curves):
        a = np.asarray(c["angle_deg"], float)
        ax_f.plot(a, np.asarray(c["force_N"], float), line_styles[i % 4], color="black", mfc="white",
                  label=f"ours: {c['label']}")
        if c.get("torque_Nmm") is not None:
            ax_t.plot(a, np.asarray(c["torque_Nmm"], float), line_styles[i % 4], color="black", mfc="white",
                      label=f"ours: {c['label']}")
    paper_markers = ["X", "P", "v", "*", "h", "o", "s", "D"]
    seen: dict[str, str] = {}
    for p in paper_points:
        ax = ax_f if p["quantity"] == "force" else ax_t
        m = seen.setdefault(p["label"], paper_markers[len(seen) % len(paper_markers)])
        lbl = p["label"] if p["label"].startswith("measured") else f"paper: {p['label']}"
        if p.get("angle_lo") is not None and p.get("lo") is not None:
            ax.fill_between([p["angle_lo"], p["angle_hi"]], p["lo"], p["hi"], color="0.8", hatch="//",
                            edgecolor="0.4", label=lbl)
        elif p.get("value") is None and p.get("angle_deg") is not None:
            ax.axvline(p["angle_deg"], color="0.3", ls=(0, (6, 3)), lw=1.2, label=lbl)
        else:
            ax.plot([p["angle_deg"]], [p["value"]], m, mfc="none" if p.get("open") else "black", mec="black",
                    ms=10 if p.get("open") else 8, mew=1.5, ls="none", label=lbl)
    for ax in (ax_f, ax_t):
        ax.set_xlim(-5, 95)
    for ax, yl, t in ((ax_f, "force through the layer (N)", "Force (Figs. 25a, 27a)"),
                      (ax_t, "torque through the layer (N·mm)", "Torque (Figs. 25b, 27b)")):
        ax.set_xlabel("angle between end-effector axis and fruit axis (°)")
        ax.set_ylabel(yl)
        ax.set_title(t)
        handles, labels = ax.get_legend_handles_labels()
        uniq = dict(zip(labels, handles))
        if uniq:  # below the axes: the curves and the paper's points stay visible
            ax.legend(uniq.values(), uniq.keys(), fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14),
                      ncol=2)
    fig.tight_layout()
    return to_png(fig)


def contour_map(XX: np.ndarray, YY: np.ndarray, ZZ: np.ndarray, x_label: str, y_label: str, z_label: str,
                title: str, marks: list[tuple[float, float, str]] = ()) -> bytes:
    """One labelled contour map, with marked points (x, y, label) drawn with distinct markers."""
    fig = Figure(figsize=(6.5, 5.0))
    ax = fig.add_subplot(1, 1, 1)
    cf = ax.contourf(XX, YY, ZZ, levels=12, cmap=CMAP)
    cs = ax.contour(XX, YY, ZZ, levels=cf.levels, colors="black", linewidths=0.6)
    _legible(ax.clabel(cs, fmt="%.2g", fontsize=8))
    markers = ["*", "X", "P", "D"]
    for i, (x, y, lbl) in enumerate(marks):
        ax.plot([x], [y], markers[i % 4], mfc="white", mec="black", ms=12, ls="none", label=lbl)
    if marks:  # below the axes, so a mark on the border is not hidden
        ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=len(marks))
    ax.set_xlabel(x_label)
    ax.set_ylabel(y_label)
    ax.set_title(title)
    fig.colorbar(cf, ax=ax, label=z_label)
    fig.tight_layout()
    return to_png(fig)


def parity(pairs: list[tuple[str, np.ndarray, np.ndarray, np.ndarray]], title: str) -> bytes:
    """Ours against the paper's value, one panel per response: ``pairs[k] = (label, paper, ours,
    angle_deg)``; the 1:1 line and a ±10% band; markers by angle range (open/filled/cross)."""
    fig = Figure(figsize=(5.2 * len(pairs), 4.8))
    axes = np.atleast_1d(fig.subplots(1, len(pairs)))
    groups = ((-np.inf, 30, "o", "none", "angle ≤ 30°"), (30, 60, "s", "black", "30° < angle ≤ 60°"),
              (60, np.inf, "X", "black", "angle > 60°"))
    for ax, (lbl, paper, ours, angle) in zip(axes, pairs):
        ok = np.isfinite(paper) & np.isfinite(ours)
        if ok.any():
            lo = float(min(paper[ok].min(), ours[ok].min(), 0.0))
            hi = float(max(paper[ok].max(), ours[ok].max())) * 1.05
            xs = np.array([lo, hi])
            ax.fill_between(xs, 0.9 * xs, 1.1 * xs, color="0.85", label="±10% of the paper")
            ax.plot(xs, xs, "k-", lw=1, label="ours = paper")
        for a0, a1, m, fc, glbl in groups:
            sel = ok & (angle > a0) & (angle <= a1)
            if sel.any():
                ax.plot(paper[sel], ours[sel], m, mfc=fc, mec="black", color="black", ms=6, ls="none", label=glbl)
        if not ok.any():
            ax.text(0.5, 0.5, "no run with a response", ha="center", va="center", transform=ax.transAxes)
        ax.set_xlabel(f"paper (Table 6): {lbl}")
        ax.set_ylabel(f"ours: {lbl}")
        if ok.any():   # nothing drawn, nothing to explain (and matplotlib warns of an empty legend)
            ax.legend(fontsize=8, loc="upper left")
    fig.suptitle(title)
    fig.tight_layout()
    return to_png(fig)
