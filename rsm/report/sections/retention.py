"""Stalk retention over a population of apples: the design and its per-point rates with Wilson
intervals, the logit-scale fit's ANOVA, the optimum for retention with time as the second goal,
and the retention at our optima, Table 10's posture and a point-to-point pick beside Table 11's
field rates (a comparison, not a fit)."""
from __future__ import annotations

import math

import numpy as np

from .. import compare
from ..bao2024 import FACTORS, label, paper_table
from ..blocks import Cell, Paragraph, Section, Table
from ..context import ReportStudy
from ...format import finite, number, p_value as fmt_p
from ..table import num_cell
from ._demo_files import FILES, any_present, frame, json_piece

ORDER = 96
VARIETY = "Red Fuji"    # the population is Red Fuji's (Tables 1-3); Table 11's Mingyue rows are another variety
FIELD_METHOD = {"optimal": "optimal", "point-to-point": "point-to-point"}


def pct(x) -> str:
    v = finite(x)
    return "—" if v is None else f"{100 * v:.1f}%"


def wilson(k: int, n: int) -> tuple[float, float]:
    from ...population.summary import wilson_interval
    return wilson_interval(int(k), int(n))


def counts(row) -> tuple[int, int]:
    """(stalks retained, apples picked) of one population summary row."""
    n = int(row["n_picked"])
    return int(round(float(row["retention_rate"]) * n)) if n else 0, n


def points_table(points) -> Table:
    rows = []
    for _, r in points.iterrows():
        k, n = counts(r)
        name = r["run"]
        name = str(int(name)) if isinstance(name, float) and name.is_integer() else str(name)
        rows.append((Cell(name),) + tuple(num_cell(r[f]) for f in FACTORS) + (
            Cell(f"{k} / {n}", "num"), Cell(pct(r["retention_rate"]), "num"),
            Cell(f"{pct(r['retention_low95'])} … {pct(r['retention_high95'])}", "num"),
            Cell(pct(r.get("share_stalk_broken")), "num"), Cell(pct(r.get("share_no_separation")), "num"),
            num_cell(r.get("force_N_mean")), num_cell(r.get("time_s_mean"))))
    cols = ("point",) + tuple(label(f) for f in FACTORS) + (
        "retained / picked", "retention", "95% Wilson", "stalk broken", "no separation", "mean force (N)",
        "mean time (s)")
    return Table("Retention per design point", cols, tuple(rows), key="retention-points",
                 notes=("Retention: apples whose layer separated with the stalk intact among the apples picked "
                        "(layer separated or stalk broken), as Table 11 counts it among successful picks.",))


def anova_table(fit) -> Table | None:
    resp = fit.result.responses.get("retention_rate") if fit is not None and fit.result is not None else None
    if resp is None or not resp.anova:
        return None
    rows = tuple((Cell(a.source), num_cell(a.sum_sq), num_cell(a.df), num_cell(a.mean_sq), num_cell(a.F),
                  Cell(fmt_p(a.p), "num")) for a in resp.anova)
    note = (f"On the empirical logit ln((k+½)/(n−k+½)) (scale: {resp.model.scale}); R² {number(resp.fit.r2)}, "
            f"adjusted {number(resp.fit.adj_r2)}, predicted {number(resp.fit.pred_r2)}.")
    return Table("ANOVA of the retention model (logit scale, Type III)", ("source", "SS", "df", "MS", "F", "p"),
                 rows, notes=(note,), key="retention-anova")


def optimum_table(opt) -> Table | None:
    sols = compare.solutions(opt)
    rows = []
    for lbl, sol in [("optimum", sols[0] if sols else None)] + [("Table 10's posture", a)
                                                                for a in compare._at_entries(opt)]:
        if sol is None:
            continue
        cells = [Cell(lbl)] + [num_cell(compare.sol_factor(sol, f)) for f in FACTORS]
        r = [compare.sol_response(sol, "retention_rate", k) for k in ("mean", "ci_low", "ci_high", "pi_low", "pi_high")]
        cells += [Cell(pct(r[0]), "num"), Cell(f"{pct(r[1])} … {pct(r[2])}", "num"),
                  Cell(f"{pct(r[3])} … {pct(r[4])}", "num"), num_cell(compare.sol_response(sol, "time_s_mean")),
                  num_cell(compare.sol_overall(sol))]
        rows.append(tuple(cells))
    if not rows:
        return None
    goals = ", ".join(f"{g.name} {g.kind} {number(g.lower)}–{number(g.upper)}" for g in opt.result.goals
                      if not g.on_factor)
    return Table("Optimum for retention, with time as the second goal", ("",) + tuple(label(f) for f in FACTORS) + (
        "retention", "95% CI", "95% PI", "mean time (s)", "D"), tuple(rows), key="retention-optimum",
        notes=(f"Goals: {goals}. The intervals are the fitted model's (least squares on the empirical logit, mapped "
               "back to the rate): they measure how well the points fit one surface, not each point's binomial "
               "count; with nearly every point at 200/200 the residual spread is small and the interval is much "
               "narrower than one point's Wilson interval (98.1–100% for 200/200). The simulated rates below are "
               "the apples' own evidence.",))


def field_rates() -> dict:
    """Table 11's Red Fuji rows: method -> (stalks retained, successful picks)."""
    t = paper_table("table11_field.csv")
    if t is None:
        return {}
    t = t[t["variety"] == VARIETY]
    return {str(r["method"]): (int(r["stalks_retained"]), int(r["successful"])) for _, r in t.iterrows()}


def predicted(fit_path, x) -> np.ndarray | None:
    from ...fit.model import load_models
    m = load_models(fit_path).get("retention_rate")
    return None if m is None else np.asarray(m.predict_intervals(np.asarray(x, float)).mean, float)


def comparison_rows(postures, p2p, fit) -> list[dict]:
    """One dict per compared posture: its simulated counts, the fit's prediction and Table 11's row."""
    field = field_rates()
    out = []
    if postures is not None:
        names = {"retention_optimum": "our optimum for retention (and time)",
                 "calibrated_optimum": "our calibrated force/time optimum", "table10": "Table 10's posture"}
        for _, r in postures.iterrows():
            k, n = counts(r)
            x = [[float(r[f]) for f in FACTORS]]
            out.append({"posture": names.get(str(r["run"]), str(r["run"])), "point": tuple(x[0]), "k": k, "n": n,
                        "fit": predicted(fit.path, x)[0] if fit is not None else None,
                        "field": "optimal", "field_counts": field.get("optimal")})
    if p2p is not None and len(p2p):
        ks, ns = zip(*(counts(r) for _, r in p2p.iterrows()))
        x = p2p[list(FACTORS)].to_numpy(float)
        pred = predicted(fit.path, x) if fit is not None else None
        out.append({"posture": f"point-to-point: pure pull, angle uniform over 0–90° ({len(p2p)} strata, "
                               f"midpoints {number(x[:, 0].min())}–{number(x[:, 0].max())}°)",
                    "point": (math.nan, float(np.mean(x[:, 1])), 0.0), "k": sum(ks), "n": sum(ns),
                    "fit": None if pred is None else float(np.mean(pred)),
                    "field": "point-to-point", "field_counts": field.get("point-to-point")})
    return out


def comparison_table(rows: list[dict]) -> Table:
    cells = []
    for r in rows:
        lo, hi = wilson(r["k"], r["n"]) if r["n"] else (math.nan, math.nan)
        fc = r["field_counts"]
        if fc:
            flo, fhi = wilson(*fc)
            rate = r["k"] / r["n"] if r["n"] else math.nan
            outside = rate < flo or rate > fhi
            verdict = Cell("outside the field's interval" if outside else "inside", "miss" if outside else "ok")
            field = (Cell(f"{r['field']}: {fc[0]} / {fc[1]}", "num"), Cell(pct(fc[0] / fc[1]), "num"),
                     Cell(f"{pct(flo)} … {pct(fhi)}", "num"), verdict)
        else:
            field = (Cell("—", "missing"),) * 4
        angle, pull, twist = r["point"]
        cells.append((Cell(r["posture"]), num_cell(None if math.isnan(angle) else angle), num_cell(pull),
                      num_cell(twist), Cell(f"{r['k']} / {r['n']}", "num"),
                      Cell(pct(r["k"] / r["n"] if r["n"] else None), "num"), Cell(f"{pct(lo)} … {pct(hi)}", "num"),
                      Cell(pct(r["fit"]), "num")) + field)
    cols = ("posture",) + tuple(label(f) for f in FACTORS) + ("retained / picked", "rate", "95% Wilson",
                                                              "fitted model", "method: retained / successful",
                                                              "rate", "95% Wilson", "simulated rate is")
    return Table("Retention at the postures beside Table 11's field trial (a comparison, not a fit)", cols,
                 tuple(cells), key="retention-table11",
                 groups=(("", 1 + len(FACTORS)), ("simulated apples", 3), ("", 1), ("Table 11, Red Fuji", 4)),
                 notes=("Simulated: the population's apples solved at the posture (their own seed, not the design's "
                        "apples). Fitted model: the logit-scale quadratic at the posture (point-to-point: averaged "
                        "over the strata). Table 11 counts stalks retained among successful picks.",))


def needed_spread(run) -> str:
    """In a pure pull along the stalk the stalk and the layer fail on the same section, so the stalk
    breaks when its failure stress is below the layer's normal strength. With independent lognormal
    strengths of equal CV c, the share broken is Phi(-ln(ratio of means) / (sqrt 2 s)), s^2 = ln(1 + c^2):
    the CV that a field rate of stalks lost would need (an approximation for pulls along the stalk)."""
    from scipy import stats

    params = ((run.data.get("population") or {}).get("params") or {}) if run is not None else {}
    stalk, layer = params.get("stalk_failure_stress_MPa") or {}, params.get("layer_normal_strength_MPa") or {}
    if stalk.get("dist") != "lognormal" or layer.get("dist") != "lognormal":
        return ""
    ratio = math.log(float(stalk["mean"]) / float(layer["mean"]))
    cv = float(stalk["sd"]) / float(stalk["mean"])
    s = math.sqrt(math.log1p(cv * cv))
    broken_now = float(stats.norm.cdf(-ratio / (math.sqrt(2) * s)))
    parts = []
    for method, (k, n) in field_rates().items():
        lost = 1 - k / n
        s_need = ratio / (math.sqrt(2) * float(stats.norm.ppf(1 - lost)))
        parts.append(f"{pct(lost)} lost ({method}) would need a CV of {pct(math.sqrt(math.expm1(s_need ** 2)))}")
    return (f"in a pull along the stalk the stalk and the layer fail on the same section, so the stalk breaks "
            f"when its failure stress is below the layer's normal strength: with the population's strengths "
            f"(means {number(stalk['mean'])} and {number(layer['mean'])} MPa, CV {pct(cv)} each) that is "
            f"{pct(broken_now)} of apples even if every pick were such a pull; " + "; ".join(parts)
            + " on each strength, against the 6.8% of the paper's repeated peak forces.")


def words(rows: list[dict], run) -> list[Paragraph]:
    out = []
    outside = []
    for r in rows:
        fc = r["field_counts"]
        if fc and r["n"]:
            flo, fhi = wilson(*fc)
            rate = r["k"] / r["n"]
            if rate < flo or rate > fhi:
                outside.append(f"{r['posture']} ({pct(rate)} against {pct(fc[0] / fc[1])}, interval "
                               f"{pct(flo)}–{pct(fhi)})")
    if outside:
        lowest = min(r["k"] / r["n"] for r in rows if r["n"])
        need = needed_spread(run)
        out.append(Paragraph(
            "The model's retention differs from Table 11 by more than the field trial's own binomial interval at: "
            + "; ".join(outside) + "."
            + (f" The model loses at most {pct(1 - lowest)} of stalks at any compared posture, so it reproduces "
               "neither the field's losses nor the difference between the two picking methods." if lowest > 0.97 else "")
            + " What it would need: " + (need + " " if need else "")
            + "Beyond the strengths' spread, the model lacks ways the field loses stalks: the stalk pulled out of "
            "the fruit's flesh (the paper's \"pulling out from the pulp\"; the model's stalk is fixed to the "
            "fruit), and the field's poses (the point-to-point arm meets the fruit from wherever it starts, "
            "including bending the stalk against the branch). Nothing here is tuned toward Table 11."))
    elif rows:
        out.append(Paragraph("At every compared posture the simulated retention lies inside Table 11's binomial "
                             "interval."))
    return out


def overall_paragraph(points) -> Paragraph:
    k, n = (sum(c) for c in zip(*(counts(r) for _, r in points.iterrows())))
    share = f"{100 * k / n:.2f}%" if n else "—"
    return Paragraph(f"Over the design: {k} of {n} picked apples kept the stalk ({share}); "
                     f"{n - k} stalk(s) broke.")


def _json_table(study, name: str, what: str, make, blocks: list, instead=None):
    """Append the table ``make`` builds from the study file ``name`` (or why it is missing:
    ``instead`` when given); return the file's JsonPiece or None."""
    piece, missing = json_piece(study, name, what)
    if piece is None:
        blocks += instead if instead is not None else missing
        return None
    table = study.safe(make, piece, what=what)
    if table is not None:
        blocks.append(table)
    return piece


def _region_text(design: dict) -> str:
    """The retention design's region in words, from its design record (factor ranges, constraints)."""
    ranges = ", ".join(f"{label(str(f.get('name')))} {number(f.get('low'))}–{number(f.get('high'))}"
                       for f in design.get("factors") or [])
    cons = design.get("constraints") or []
    if not ranges:
        return "the design's region"
    return ranges + (f" with {'; '.join(f'`{c}`' for c in cons)}" if cons else "")


def build(study: ReportStudy) -> Section | None:
    if not study.paper and not any_present(study, [n for n in FILES if n.startswith("retention")]):
        return None
    blocks: list = []
    run, miss = json_piece(study, "retention_run", "the retention campaign's summary")
    design, _ = json_piece(study, "retention_design", "")
    points, miss2 = frame(study, "retention", "the retention study's per-point summary")
    blocks += miss + miss2
    if run is not None:
        pop = run.data.get("population") or {}
        n_points, n_apples = run.data.get("rows"), pop.get("samples")
        eff = finite((design.data if design is not None else {}).get("d_efficiency_percent"))
        pull_low = next((finite(f.get("low")) for f in (design.data if design is not None else {}).get("factors") or []
                         if f.get("name") == "pull_mm_s"), None)
        blocks.append(Paragraph(
            f"Population: {pop.get('name')} (`{pop.get('file')}`; seed {pop.get('seed')}), {n_apples} apples at each "
            f"of {n_points} design points ({run.data.get('runs')} solves, {run.data.get('fidelity')} fidelity, on the "
            f"calibrated solver `{run.data.get('params_file')}`). The design is D-optimal for the quadratic over "
            + _region_text(design.data if design is not None else {})
            + (f", D-efficiency {number(eff)}%" if eff is not None else "")
            + f": the logit-scale quadratic has 10 coefficients, which {n_points} points estimate with "
            f"{(n_points or 0) - 10} residual df."
            + (f" Why every point pulls (at least {number(pull_low)} mm/s): on the calibrated solver the fruit slips in "
               "the chuck's jaws under a twist alone and the layer may not separate (section 10's twist-only runs), "
               "and a point that picks no apple has no retention rate (`scripts/demo.sh`, step 9)."
               if pull_low else "")))
        blocks.append(Paragraph(
            "Why strengths vary: with the geometry of Tables 1–3 alone the stalk's and the layer's capacities scale "
            "together (the layer is the stalk's section), and no stalk broke (720 of 720 apples over Table 6's 36 "
            "points at coarse fidelity, README.md). Tables 2–3 print means only, so the spread is an assumption, stated in the population file: "
            "6.8% on each strength, the pooled scatter of the paper's repeated orchard peak forces (Section 2.6), "
            "chosen once and not adjusted toward Table 11."))
    if points is not None:
        blocks.append(study.safe(points_table, points, what="retention per point") or Paragraph(""))
        total = study.safe(overall_paragraph, points, what="retention over the design")
        if total is not None:
            blocks.append(total)
    constant = None
    if points is not None and "retention_rate" in points.columns and points["retention_rate"].nunique() == 1:
        constant = [Paragraph(f"Retention is {pct(points['retention_rate'].iloc[0])} at every design point: a "
                              "constant response has no model, so there is no ANOVA and no optimum for retention "
                              "(time alone would decide).", "missing")]
    fit = _json_table(study, "retention_fit", "the retention fit", anova_table, blocks, constant)
    _json_table(study, "retention_optimise", "the retention optimum", optimum_table, blocks, constant)
    postures, miss = frame(study, "retention_postures", "retention at the compared postures")
    p2p, miss2 = frame(study, "retention_point_to_point", "retention of a point-to-point pick")
    blocks += miss + miss2
    rows = study.safe(comparison_rows, postures, p2p, fit, what="postures beside Table 11", default=[])
    if rows:
        blocks.append(comparison_table(rows))
        blocks.append(Paragraph(
            "Point-to-point, as read from Section 3.3: on the last five trees the arm went from its starting point "
            "straight to the fruit, \"not taking into account the attitude of the fruit\", and picked by direct "
            "pulling. So: no twist, and the angle between the end effector and the fruit's axis uncontrolled — "
            "here uniform over 0–90°, six 15° strata of equally many apples, at 5 mm/s (Table 6's slowest pure "
            "pull, inside the fitted region; the quasi-static solver hardly depends on the speed). The optimal "
            "method of Table 11 used Table 10's posture, so that row is the like-for-like comparison."))
        blocks += study.safe(words, rows, run, what="retention in words", default=[])
    return Section("retention", "Stalk retention over a population of apples (Table 11)", tuple(blocks))
