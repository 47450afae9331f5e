"""Text renderings of an optimisation: the terminal table and the Markdown report."""
from __future__ import annotations

from ..format import general, markdown_table
from .result import OptimisationResult, Solution
from .sweep import SweepResult


def _flags(s: Solution) -> str:
    out = []
    if s.on_bound:
        out.append("on bound " + ", ".join(s.on_bound))
    if s.on_constraint:
        out.append("on constraint " + "; ".join(s.on_constraint))
    if s.outside_bounds:
        out.append("outside bounds: " + ", ".join(s.outside_bounds))
    if s.outside_fitted_range:
        out.append("outside fitted range: " + ", ".join(s.outside_fitted_range))
    if s.outside_design_hull:
        out.append("outside the design's convex hull")
    return "; ".join(out) or "-"


def solution_rows(result: OptimisationResult, solutions, first_col: str = "#") -> list[str]:
    p = result.problem
    head = ([first_col] + p.factor_names + [f"{r} (95% PI)" for r in p.response_names]
            + [f"d({g.name})" for g in p.goals if g.counted] + ["D", "flags"])
    rows = []
    for label, s in solutions:
        cells = [label] + [general(s.factors[n]) for n in p.factor_names]
        cells += [f"{general(s.responses[r].mean)} ({general(s.responses[r].pi_low)}, "
                  f"{general(s.responses[r].pi_high)})" for r in p.response_names]
        cells += [f"{s.desirability[g.name]:.4f}" for g in p.goals if g.counted]
        cells += [f"{s.overall:.6f}", _flags(s)]
        rows.append(cells)
    return markdown_table(rows, head).splitlines()


def goal_rows(result: OptimisationResult) -> list[str]:
    rows = []
    for g in result.problem.goals:
        weight = "-" if g.gated else (
            f"{g.weight_low:g}:{g.weight_high:g}" if g.kind == "target" else f"{g.weight_low:g}")
        imp = str(g.importance) if g.counted else "- (not counted)"
        if g.kind == "equal":   # held at its value: the tolerance band is no limit a user set
            rows.append([g.name, "factor", "equal (held)", "-", f"{g.target:g}", "-", weight, imp])
            continue
        on = "factor" if g.on_factor else "POE" if g.name.endswith(".poe") else "response"
        rows.append([g.name, on, g.kind, f"{g.lower:g}",
                     "-" if g.target is None else f"{g.target:g}", f"{g.upper:g}", weight, imp])
    return markdown_table(rows, ["name", "on", "goal", "lower", "target", "upper", "weight", "importance"]).splitlines()


def sweep_rows(sw: SweepResult, result: OptimisationResult) -> list[str]:
    p = result.problem
    head = [sw.spec.label, "D"] + p.factor_names + p.response_names + ["flags"]
    rows = []
    for pt in sw.points:
        s = pt.best
        cells = [f"{pt.value:g}", f"{s.overall:.6f}"] + [general(s.factors[n]) for n in p.factor_names]
        cells += [general(s.responses[r].mean) for r in p.response_names] + [_flags(s)]
        rows.append(cells)
    return markdown_table(rows, head).splitlines()


def summary_lines(result: OptimisationResult) -> list[str]:
    best = result.best
    lines = []
    if result.no_desirable_point:
        lines.append("No point within the bounds and constraints gives D > 0: the goals cannot all be met; "
                     "the point listed violates the limits least.")
    if result.plateau:
        lines.append(f"D is flat at its best value over {100 * result.sample_fraction_at_best:.1f}% of the "
                     f"sampled region: the best point is one of many equally desirable ones.")
    if best.on_bound:
        lines.append("The best point lies on the bound(s) " + ", ".join(best.on_bound)
                     + ": widening them may raise D.")
    if best.outside_design:
        lines.append("The best point lies outside the region the design covers (" + _flags(best) + ").")
    return lines


def terminal_text(result: OptimisationResult, at: list[tuple[str, Solution]], sweeps: list[SweepResult]) -> str:
    out = [*result.problem.warnings]
    out.append(f"{len(result.solutions)} distinct solution(s), best first (seed {result.seed}):")
    out += solution_rows(result, [(str(i + 1), s) for i, s in enumerate(result.solutions)])
    out += summary_lines(result)
    if at:
        out.append("")
        out.append("Given point(s), evaluated the same way:")
        out += solution_rows(result, [(label, s) for label, s in at], first_col="point")
        for label, s in at:
            out.append(f"{label}: D = {s.overall:.6f} vs best D = {result.best.overall:.6f} "
                       f"(difference {s.overall - result.best.overall:+.6f})")
    for sw in sweeps:
        out.append("")
        out.append(f"Sweep of {sw.spec.label}:")
        out += sweep_rows(sw, result)
    return "\n".join(out) + "\n"


TITLE = "# Desirability optimisation"  # the first line: how a rerun tells an earlier report from a user's file


def markdown_report(result: OptimisationResult, at, sweeps, command: list[str], plot_name: str | None) -> str:
    out = [TITLE, "", "Command: `" + " ".join(command) + "`", "", "## Goals", ""]
    out += goal_rows(result)
    if result.problem.observed_limits:
        out += ["", "Limits not given, so Design-Expert's: " + ", ".join(
            f"{n} its {'observed' if n in result.problem.response_names else 'fitted'} range"
            for n in result.problem.observed_limits) + "."]
    out += ["", "Bounds: " + ", ".join(f"{b.name} {b.low:g}-{b.high:g}" for b in result.problem.bounds)]
    if result.problem.constraints:
        out += ["", "Constraints: " + "; ".join(dict.fromkeys(c.text for c in result.problem.constraints))]
    out += ["", "## Solutions (best first)", ""]
    out += solution_rows(result, [(str(i + 1), s) for i, s in enumerate(result.solutions)])
    lines = summary_lines(result)
    if lines:
        out += [""] + [f"- {x}" for x in lines]
    if at:
        out += ["", "## Given points", ""]
        out += solution_rows(result, [(label, s) for label, s in at], first_col="point")
        out.append("")
        for label, s in at:
            out.append(f"- {label}: D = {s.overall:.6f}, best D = {result.best.overall:.6f} "
                       f"(difference {s.overall - result.best.overall:+.6f}).")
    for sw in sweeps:
        out += ["", f"## Sweep of {sw.spec.label}", ""]
        out += sweep_rows(sw, result)
    if plot_name:
        out += ["", "## Desirability contour", "", f"![overall desirability D]({plot_name})"]
    for w in result.problem.warnings:
        out += ["", f"> {w}"]
    return "\n".join(out) + "\n"


def poe_rows(rows: list[dict], factor_sd: dict[str, float]) -> list[str]:
    """The propagation-of-error table (rsm optimise --factor-sd): each point's predicted mean, its
    POE (the sd of one run there when the factors err by ``factor_sd``), the part from the factors
    alone, and the factor whose slope contributes most."""
    table = []
    for r in rows:
        share = r["first_order_share"]
        top = max(share, key=share.get) if share else None
        table.append([r["label"], r["response"], general(r["mean"]), general(r["poe"]), general(r["from_factors_sd"]),
                      general(r["residual_sd"]), f"{top} ({100 * share[top]:.0f}%)" if top else "-",
                      f"{100 * r.get('curvature_share', 0.0):.0f}%"])
    sds = ", ".join(f"{k} {v:g}" for k, v in factor_sd.items())
    return ([f"Propagation of error, each factor off its setting by a normal error of sd {sds} (POE = "
             "sqrt(variance transmitted from the factors + residual variance), exact for a model of order at "
             "most two):", ""]
            + markdown_table(table, ["point", "response", "predicted", "POE", "from the factors", "residual sd",
                                     "largest slope share", "curvature share"]).splitlines())
