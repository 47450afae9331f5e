"""The calibration's Markdown page and figures (residuals against each input, measured against predicted)."""
from __future__ import annotations

from pathlib import Path


def _f(v, digits=4):
    return "—" if v is None else f"{v:.{digits}g}"


def _carried_by(drops, shown: int = 3) -> str:
    """The rows with the largest change in the residual sum, as 'line: share' of the whole drop."""
    if not drops:
        return "—"
    total = sum(d["drop"] for d in drops)
    if total <= 0:
        return "—"
    parts = [f"{d['line']}: {100 * d['drop'] / total:.0f}%" for d in drops[:shown]]
    return ", ".join(parts) + (f" (+{len(drops) - shown} more)" if len(drops) > shown else "")


def noise_text(noise: dict) -> str:
    """The noise model in words: which rows are weighted by their own sd and which by the relative
    noise, and where that came from (``result["noise"]``: relative_noise, source, weighting counts)."""
    counts = noise.get("weighting") or {}
    n_sd, n_rel = int(counts.get("sd", 0)), int(counts.get("relative", 0))
    parts = []
    if n_sd:
        parts.append(f"{n_sd} row{'s' if n_sd != 1 else ''} weighted by {'their' if n_sd != 1 else 'its'} own sd "
                     "(standard error sd / sqrt(n))")
    if n_rel:
        rel, source = noise.get("relative_noise"), str(noise.get("source", ""))
        origin = ("as given" if source == "given" else
                  f"estimated from {source}" if source.startswith("replicates")
                  else source)
        parts.append(f"{n_rel} row{'s' if n_rel != 1 else ''} without an sd weighted by a relative noise of "
                     f"{100 * rel:.3g}% of the value (standard error that / sqrt(n); {origin})"
                     if isinstance(rel, (int, float)) else f"{n_rel} rows weighted relatively")
    return ("; ".join(parts) + ".") if parts else "no rows."


def markdown(result: dict, title: str = "Calibration") -> str:
    """The page for ``result`` (the JSON of ``CalibrationResult.to_json()`` plus provenance)."""
    lines = [f"# {title}", ""]
    if result.get("data"):
        lines += [f"Data: `{result['data']}`. Model: {result.get('model', 'as given')}.", ""]
    lines += [f"Rule: {result['rule']['text']} (alpha = {result['rule']['alpha']}).", "",
              f"Noise: {noise_text(result.get('noise') or {})}", "", "## Effects added", ""]
    if result["effects_added"]:
        lines += ["| effect | parameters | 95% interval | held-out RMSE before | after | chi-square drop | threshold "
                  "| carried by (line: share of the drop) |",
                  "|---|---|---|---|---|---|---|---|"]
        for a in result["effects_added"]:
            params = ", ".join(f"{k} = {_f(v)}" for k, v in a["parameters"].items())
            ivs = ", ".join(f"[{_f(lo)}, {_f(hi)}]" for lo, hi in a["interval"].values())
            lines.append(f"| {a['effect']} | {params} | {ivs} | {_f(a['heldout_rmse_before'])} | "
                         f"{_f(a['heldout_rmse_after'])} | {_f(a['chi2_drop'])} | {_f(a['chi2_threshold'])} | "
                         f"{_carried_by(a.get('drop_by_line'))} |")
    else:
        lines.append("None.")
    lines += ["", "## Ambiguous", ""]
    lines += [f"- {', '.join(a)}: explain the residual equally within noise" for a in result["ambiguous"]] or ["None."]
    lines += ["", "## Rejected", ""]
    lines += [f"- {r['effect']}: {r['reason']}" for r in result["rejected"]] or ["None."]
    lines += ["", "## Error per quantity (before -> after; held-out = leave one group out; rows without a "
                  "value, if any, are left out of the errors and counted beside the rows)", "",
              "| quantity | rows | RMSE | rel. RMSE | held-out RMSE | held-out rel. RMSE |", "|---|---|---|---|---|---|"]
    for q, b in result["error_before"].items():
        a = result["error_after"][q]
        lines.append(f"| {q} | {_rows(b, a)} | {_f(b['rmse'])} -> {_f(a['rmse'])} | {_f(b['rel_rmse'])} -> "
                     f"{_f(a['rel_rmse'])} | {_f(b['heldout_rmse'])} -> {_f(a['heldout_rmse'])} | "
                     f"{_f(b['heldout_rel_rmse'])} -> {_f(a['heldout_rel_rmse'])} |")
    lines += ["", "## Unexplained residuals", ""]
    if result["unexplained"]:
        lines += ["| line | group | quantity | angle | pull | twist | measured | held-out after | z |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for u in result["unexplained"]:
            lines.append(f"| {u['line']} | {u['group']} | {u['quantity']} | {_f(u['angle_deg'])} | "
                         f"{_f(u['pull_mm_s'])} | {_f(u['twist_rad_s'])} | {_f(u['measured'])} | "
                         f"{_f(u['heldout_after'])} | {u['heldout_z']:.2f} |")
    else:
        lines.append("None beyond what noise explains.")
    sweeps = [r for r in result["residuals"] if "sweep_runner_up" in r]
    if sweeps:
        lines += ["", "## Angle sweeps: how well the model's extremum is defined", "",
                  "| line | quantity | measured | model (after) | second extremum of the model's curve | "
                  "its value beyond the best |", "|---|---|---|---|---|---|"]
        noise = (result.get("noise") or {}).get("relative_noise")
        for r in sweeps:
            ru = r["sweep_runner_up"]
            second, gap = ("none", "—") if ru is None else (f"{_f(ru['angle_deg'])}°", f"{100 * ru['gap_rel']:.2g}%")
            if ru is not None and noise is not None and ru["gap_rel"] < noise:
                gap += " (within the relative noise)"
            lines.append(f"| {r['line']} | {r['quantity']} | {_f(r['measured'])} | {_f(r['after'])} | {second} | {gap} |")
        lines += ["", "A gap within the measurement noise means the extremum's angle is ill-conditioned: a small "
                      "change of the model moves it to the other extremum, so the residual of that row jumps."]
    if result.get("not_used"):
        lines += ["", f"Rows not used (the model does not predict their quantity): "
                      f"{', '.join(str(r['line']) for r in result['not_used'])}."]
    return "\n".join(lines) + "\n"


def plot_residuals(result: dict, folder: Path) -> list[Path]:
    """Per quantity: relative residual before and after against each input, and measured
    against predicted. Returns the PNG paths."""
    from ..figures import new_figure, save_figure

    folder = Path(folder)
    paths = []
    quantities = dict.fromkeys(r["quantity"] for r in result["residuals"])
    for q in quantities:
        rows = [r for r in result["residuals"] if r["quantity"] == q]
        fig = new_figure(figsize=(13, 3.2))
        axes = fig.subplots(1, 4)
        for ax, name in zip(axes[:3], ("angle_deg", "pull_mm_s", "twist_rad_s")):
            for key, colour in (("before", "C3"), ("after", "C0")):
                pts = [(r[name], (r[key] - r["measured"]) / abs(r["measured"])) for r in rows
                       if r[key] is not None and r[name] is not None]
                if pts:
                    ax.scatter(*zip(*pts), s=14, color=colour, label=key)
            ax.axhline(0, color="k", lw=0.6)
            ax.set_xlabel(name)
            ax.set_ylabel("(predicted - measured) / measured")
        if axes[0].get_legend_handles_labels()[0]:
            axes[0].legend(fontsize=7)
        ax = axes[3]
        for key, colour in (("before", "C3"), ("after", "C0")):
            pts = [(r["measured"], r[key]) for r in rows if r[key] is not None]
            if pts:
                ax.scatter(*zip(*pts), s=14, color=colour, label=key)
        lim = [min(r["measured"] for r in rows), max(r["measured"] for r in rows)]
        ax.plot(lim, lim, color="k", lw=0.6)
        ax.set_xlabel(f"measured {q}")
        ax.set_ylabel(f"predicted {q}")
        fig.suptitle(q, fontsize=9)
        fig.tight_layout()
        paths.append(save_figure(fig, folder / f"calibrate_{q}_residuals.png", dpi=110))
    return paths


def _rows(before: dict, after: dict) -> str:
    """The row count, with the rows the model gave no value for (before -> after, held out) if any."""
    counts = (before.get("missing", 0), after.get("missing", 0), before.get("heldout_missing", 0),
              after.get("heldout_missing", 0))
    if not any(counts):
        return str(before["rows"])
    return f"{before['rows']} (no value: {counts[0]} -> {counts[1]}, held out {counts[2]} -> {counts[3]})"
