"""Paper-versus-ours tables. Each comparison shows the paper's value, ours and the relative
difference; the paper's values come from rsm/data/bao2024/, ours from the study's files.

Two kinds of "ours": the refit of the paper's own Table 6 (tests the statistics) and the fit of
our solver's runs (tests the solver). Both are compared with the printed tables.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..terms import term_from_dict, term_label
from . import misprints
from .bao2024 import (FACTOR_LABELS, FACTORS, OUR_FIT_LABEL, PAPER_ANOVA, PAPER_EQUATIONS, PAPER_FIT_LABEL,
                      RESPONSE_LABELS, RESPONSES, label, paper_table)
from .load import JsonPiece, Study, finite
from .table import Cell, Table, diff_cell, fmt, fmt_p, num_cell, rel_diff, text_cell

STAT_LABELS = {"std_dev": "Std. dev.", "mean": "Mean", "cv_percent": "C.V. %", "r2": "R²", "adj_r2": "Adj. R²",
               "pred_r2": "Pred. R²", "press": "PRESS", "adeq_precision": "Adeq. precision"}


# --------------------------------------------------------------------------- fit JSON access
@dataclass(frozen=True)
class FitSource:
    """One fit JSON under the name the report gives it ("refit of Table 6", "our runs")."""

    label: str
    piece: JsonPiece

    @property
    def factor_names(self) -> list[str]:
        return [str(f.get("name")) for f in self.piece.data.get("factors", []) if isinstance(f, dict)]

    def response(self, name: str) -> dict:
        r = (self.piece.data.get("responses") or {}).get(name)
        return r if isinstance(r, dict) else {}

    @property
    def responses(self) -> list[str]:
        r = self.piece.data.get("responses")
        return list(r) if isinstance(r, dict) else []


def fit_sources(study: Study) -> list[FitSource]:
    out = []
    if study.paper_fit is not None:
        out.append(FitSource(PAPER_FIT_LABEL, study.paper_fit))
    if study.fit is not None:
        out.append(FitSource(OUR_FIT_LABEL, study.fit))
    return out


def norm_source(text) -> str:
    s = "".join(ch if ch.isalnum() or ch in ":^" else "_" for ch in str(text).strip().lower()).strip("_")
    while "__" in s:
        s = s.replace("__", "_")
    aliases = {"total": "cor_total", "corrected_total": "cor_total", "cor_total": "cor_total", "error": "residual",
               "residuals": "residual", "resid": "residual", "lack_of_fit": "lack_of_fit", "pure_error": "pure_error"}
    return aliases.get(s, s)


def term_key(term, names: list[str]) -> str | None:
    """A model term from a fit JSON (mapping, label string or None) as the reference files name it."""
    if term is None:
        return None
    if isinstance(term, dict):
        if not term:
            return "intercept"
        try:
            return term_label(term_from_dict(term, names), names)
        except ValueError:
            return None
    return norm_source(term)


def responses_of(study: Study) -> list[str]:
    """The paper's two responses first, then any other response a fit of the study has."""
    out = list(RESPONSES)
    for src in fit_sources(study):
        out += [r for r in src.responses if r not in out]
    return out


def anova_rows(source: FitSource, response: str) -> dict[str, dict]:
    out = {}
    for row in source.response(response).get("anova") or []:
        if not isinstance(row, dict):
            continue
        key = term_key(row.get("term"), source.factor_names) or norm_source(row.get("source", ""))
        out.setdefault(key, row)
    return out


def coefficient_rows(source: FitSource, response: str, units: str) -> dict[str, dict]:
    coefs = source.response(response).get("coefficients") or {}
    rows = coefs.get(units) if isinstance(coefs, dict) else None
    out = {}
    for row in rows or []:
        if isinstance(row, dict):
            key = term_key(row.get("term"), source.factor_names)
            if key is None:
                key = "intercept"
            out.setdefault(key, row)
    return out


# --------------------------------------------------------------------------- comparison helpers
def _compare_cells(paper_value, ours_values: list, tol: float | None = None, sig: int = 4,
                   paper_cls: str = "", paper_title: str = "", p_value: bool = False) -> list[Cell]:
    """[paper, ours1, Δ1, ours2, Δ2, ...]; p-values printed as bounds ('<0.0001') are compared as bounds."""
    bound = misprints._bound(paper_value) if isinstance(paper_value, str) else None
    if p_value:
        pc = Cell(str(paper_value).replace("<", "< ") if bound else fmt_p(finite(paper_value)),
                  ("num " + paper_cls).strip(), paper_title)
    else:
        pv = finite(paper_value)
        pc = Cell(fmt(pv, sig) if pv is not None else (str(paper_value) if paper_value not in (None, "")
                                                        and not _is_nan(paper_value) else "—"),
                  ("num " + paper_cls).strip(), paper_title)
    cells = [pc]
    for ours in ours_values:
        o = finite(ours)
        cells.append(Cell(fmt_p(o) if p_value else fmt(o, sig), "num" if o is not None else "num missing"))
        if bound is not None:
            op, b = bound
            if o is None:
                cells.append(Cell("—", "num missing"))
            else:
                inside = o < b if op.startswith("<") else o > b
                cells.append(Cell("within bound" if inside else "outside bound",
                                  "num ok" if inside else "num miss"))
        else:
            cells.append(diff_cell(o, finite(paper_value), tol))
    return cells


def _is_nan(v) -> bool:
    try:
        return math.isnan(float(v))
    except (TypeError, ValueError):
        return False


def _ours_headers(sources: list[FitSource]) -> list[str]:
    out = []
    for s in sources:
        out += [s.label, "Δ"]
    return out


# --------------------------------------------------------------------------- Table 6
def match_rows(paper: pd.DataFrame, ours: pd.DataFrame, factors: list[str]) -> list[int | None]:
    """For each paper row, the index of our row at the same factor setting (within 0.5% of the
    paper's range of each factor, so 3.14 matches π), or None."""
    span = np.array([max(float(paper[f].max() - paper[f].min()), 1e-12) for f in factors])
    if not all(f in ours.columns for f in factors):
        return [None] * len(paper)
    ox = ours[factors].apply(pd.to_numeric, errors="coerce").to_numpy(float)
    used: set[int] = set()
    out: list[int | None] = []
    for px in paper[factors].to_numpy(float):
        d = np.nanmax(np.abs(ox - px) / span, axis=1) if len(ox) else np.array([])
        order = np.argsort(d) if len(d) else []
        pick = None
        for j in order:
            if d[j] <= 0.005 and int(j) not in used:
                pick = int(j)
                break
        if pick is not None:
            used.add(pick)
        out.append(pick)
    return out


def status_of(row: pd.Series) -> str:
    s = row.get("status")
    if s is None or (isinstance(s, float) and math.isnan(s)):
        return "ok"
    return str(s)


def design_table(study: Study) -> tuple[Table, dict]:
    """Table 6 with our solver's responses beside the paper's. Returns the table and a summary
    (matched, ok, failed counts; RMS and largest relative differences per response)."""
    paper = paper_table("table6_runs.csv")
    factors = list(FACTORS)
    responses = list(RESPONSES)
    ours = study.results.frame if study.results is not None else None
    src = "results"
    if ours is None and study.design is not None:
        ours, src = study.design.frame, "design"
    matches = match_rows(paper, ours, factors) if ours is not None else [None] * len(paper)
    rows, diffs = [], {r: [] for r in responses}
    n_failed = 0
    for (_, prow), j in zip(paper.iterrows(), matches):
        orow = ours.iloc[j] if j is not None else None
        status = status_of(orow) if orow is not None and src == "results" else None
        cells = [Cell(str(int(prow["order"])), "num")]
        cells += [num_cell(prow[f]) for f in factors]
        for r in responses:
            value = None
            if orow is not None and src == "results" and status == "ok" and r in orow.index:
                value = finite(orow[r])
            cells += _compare_cells(prow[r], [value])
            d = rel_diff(value, prow[r])
            if d is not None:
                diffs[r].append(d)
        if orow is None:
            cells.append(Cell("not in our design" if src == "design" or ours is not None else "no results",
                              "missing"))
        elif status is None:
            cells.append(Cell("not run", "missing"))
        else:
            reason = orow.get("reason") if "reason" in orow.index else None
            reason = "" if reason is None or (isinstance(reason, float) and math.isnan(reason)) else str(reason)
            if status != "ok":
                n_failed += 1
            cells.append(Cell(status, "ok" if status == "ok" else "miss", reason))
        rows.append(tuple(cells))
    summary = {"n_paper": len(paper), "n_matched": sum(m is not None for m in matches), "n_failed": n_failed,
               "n_results": 0 if study.results is None else len(study.results.frame)}
    if study.results is not None:
        frame = study.results.frame
        st = frame["status"].astype(str) if "status" in frame.columns else pd.Series(["ok"] * len(frame))
        summary["n_ok"] = int((st == "ok").sum())
        summary["statuses"] = {k: int(v) for k, v in st.value_counts().items()}
    notes = []
    for r in responses:
        if diffs[r]:
            arr = np.asarray(diffs[r])
            k = int(np.argmax(np.abs(arr)))
            summary[f"{r}_rms_rel"] = float(np.sqrt(np.mean(arr ** 2)))
            summary[f"{r}_max_rel"] = float(arr[k])
            notes.append(f"{label(r)}: RMS relative difference {100 * summary[f'{r}_rms_rel']:.1f}% over "
                         f"{len(arr)} runs; largest {100 * arr[k]:+.1f}%.")
    if study.results is None:
        notes.append("No results file: our responses are missing (run `rsm run`).")
    elif summary["n_matched"] < len(paper):
        notes.append(f"{len(paper) - summary['n_matched']} of the paper's {len(paper)} settings are not in our "
                     "results.")
    if n_failed:
        notes.append(f"{n_failed} of our runs at the paper's settings did not give a response "
                     "(status other than ok; hover the status for the reason).")
    columns = ("run",) + tuple(label(f) for f in factors)
    for r in responses:
        columns += ("paper", "ours", "Δ")
    columns += ("status",)
    groups = (("", 1 + len(factors)), (label("force_N"), 3), (label("time_s"), 3), ("", 1))
    return Table("Design (Table 6) with our solver's responses", columns, tuple(rows), groups, tuple(notes),
                 key="design"), summary


def extra_runs_table(study: Study) -> Table | None:
    """Our runs that are not at one of the paper's settings (a different design)."""
    if study.results is None:
        return None
    paper = paper_table("table6_runs.csv")
    factors = list(FACTORS)
    frame = study.results.frame
    matched = {j for j in match_rows(paper, frame, factors) if j is not None}
    rest = [i for i in range(len(frame)) if i not in matched]
    if not rest:
        return None
    cols = [c for c in frame.columns if c != "run_key"]
    rows = []
    for i in rest:
        row = frame.iloc[i]
        rows.append(tuple(num_cell(row[c]) if isinstance(row[c], (int, float, np.number)) else text_cell(row[c])
                          for c in cols))
    return Table("Our runs not at a setting of Table 6", tuple(cols), tuple(rows), key="extra-runs")


# --------------------------------------------------------------------------- ANOVA / fit statistics
ANOVA_PARTS = {"ss": (("df", "df", False), ("sum_sq", "sum of squares", False)),
               "fp": (("F", "F", False), ("p", "p", True))}


def anova_table(study: Study, response: str, part: str = "ss") -> Table | None:
    """One half of the ANOVA next to the printed table: ``part`` "ss" (df and sums of squares)
    or "fp" (F and p); split so each table fits a page width."""
    name, printed = PAPER_ANOVA.get(response, (None, None))
    paper = paper_table(f"{name}.csv") if name else None
    sources = fit_sources(study)
    if paper is None and not sources:
        return None
    flagged = misprints.anova_inconsistencies(paper) if paper is not None else {}
    ours_rows = [anova_rows(s, response) for s in sources]
    keys = list(paper["source"]) if paper is not None else []
    for rows in ours_rows:
        keys += [k for k in rows if k not in keys]
    out = []
    for key in keys:
        prow = paper[paper["source"] == key].iloc[0] if paper is not None and key in set(paper["source"]) else None
        cells = [Cell(key)]
        for col, _, is_p in ANOVA_PARTS[part]:
            note = ""
            if prow is not None:
                note = misprints.listed(name, key, col) or flagged.get((key, col), "")
            pv = prow[col] if prow is not None else None
            cells += _compare_cells(pv, [rows.get(key, {}).get(col) for rows in ours_rows], p_value=is_p,
                                    paper_cls="misprint" if note else "", paper_title=note)
        out.append(tuple(cells))
    ours_h = _ours_headers(sources)
    columns = ("source",)
    groups = [("", 1)]
    for _, what, _ in ANOVA_PARTS[part]:
        columns += (printed or "paper",) + tuple(ours_h)
        groups.append((what, 1 + len(ours_h)))
    notes = ["Marked cells (†) are printed values that are inconsistent: hover for why. Δ is (ours − paper) / "
             "|paper|" + ("; p-values printed as bounds are compared as bounds." if part == "fp" else ".")]
    for m in ("paper_fit", "fit"):
        if getattr(study, m) is None:
            notes.append("Missing: " + ("the refit of Table 6 (reports/paper_fit.json)." if m == "paper_fit"
                                        else "the fit of our runs (reports/fit.json)."))
    what = "degrees of freedom and sums of squares" if part == "ss" else "F and p"
    return Table(f"ANOVA for {label(response)}, {what}: {printed or 'no printed table'} next to our fits", columns,
                 tuple(out), tuple(groups), tuple(notes), key=f"anova-{response}" + ("" if part == "ss" else "-fp"))


def fit_statistics_table(study: Study, response: str) -> Table | None:
    paper = paper_table("fit_statistics.csv")
    sources = fit_sources(study)
    prow = None
    if paper is not None and response in set(paper["response"]):
        prow = paper[paper["response"] == response].iloc[0]
    if prow is None and not sources:
        return None
    rows = []
    for stat, text in STAT_LABELS.items():
        note = misprints.listed("fit_statistics", response, stat)
        pv = prow[stat] if prow is not None and stat in prow.index else None
        ours = [(s.response(response).get("fit") or {}).get(stat) for s in sources]
        rows.append(tuple([Cell(text)] + _compare_cells(pv, ours, paper_cls="misprint" if note else "",
                                                        paper_title=note)))
    _, printed = PAPER_ANOVA.get(response, ("", "paper"))
    return Table(f"Fit statistics for {label(response)}", ("statistic", printed) + tuple(_ours_headers(sources)),
                 tuple(rows), notes=("Marked cells (†) are misprints listed in rsm/data/bao2024/README.md.",),
                 key=f"fitstats-{response}")


def coefficient_table(study: Study, response: str) -> Table | None:
    paper = paper_table("equations_actual.csv")
    sources = fit_sources(study)
    prow = None
    if paper is not None and response in set(paper["response"]):
        prow = paper[paper["response"] == response].iloc[0]
    if prow is None and not sources:
        return None
    terms = [c for c in paper.columns if c != "response"] if paper is not None else []
    ours_rows = [coefficient_rows(s, response, "actual") for s in sources]
    for rows in ours_rows:
        terms += [k for k in rows if k not in terms]
    out = []
    for t in terms:
        note = misprints.listed("equations_actual", response, t)
        pv = prow[t] if prow is not None and t in prow.index else None
        ours = [rows.get(t, {}).get("estimate") for rows in ours_rows]
        out.append(tuple([Cell(t)] + _compare_cells(pv, ours, paper_cls="misprint" if note else "",
                                                    paper_title=note)))
    eq = PAPER_EQUATIONS.get(response, "paper")
    return Table(f"Coefficients of {label(response)} in actual units: {eq} next to our fits",
                 ("term", eq) + tuple(_ours_headers(sources)), tuple(out), key=f"coef-{response}")


def coded_coefficient_table(study: Study, response: str) -> Table | None:
    """Coded-unit coefficients with standard errors and VIF (the paper prints none to compare)."""
    sources = fit_sources(study)
    per = [coefficient_rows(s, response, "coded") for s in sources]
    if not any(per):
        return None
    terms: list[str] = []
    for rows in per:
        terms += [k for k in rows if k not in terms]
    out = []
    for t in terms:
        cells = [Cell(t)]
        for rows in per:
            r = rows.get(t, {})
            cells += [num_cell(finite(r.get("estimate"))), num_cell(finite(r.get("se"))),
                      num_cell(finite(r.get("vif")), 3)]
        out.append(tuple(cells))
    cols = ("term",)
    groups = [("", 1)]
    for s in sources:
        cols += ("estimate", "s.e.", "VIF")
        groups.append((s.label, 3))
    return Table(f"Coefficients of {label(response)} in coded units (−1 … +1)", cols, tuple(out), tuple(groups),
                 ("The paper prints coefficients in actual units only.",), key=f"coded-{response}")


def equations(study: Study, response: str) -> list[tuple[str, str, str]]:
    """(fit label, units, equation text) for every fit that has one."""
    out = []
    for s in fit_sources(study):
        eq = s.response(response).get("equation") or {}
        if isinstance(eq, dict):
            for units in ("coded", "actual"):
                if isinstance(eq.get(units), str):
                    out.append((s.label, units, eq[units]))
    return out


# --------------------------------------------------------------------------- optimisation
def solutions(piece: JsonPiece | None) -> list[dict]:
    if piece is None:
        return []
    sols = piece.data.get("solutions")
    return [s for s in sols if isinstance(s, dict)] if isinstance(sols, list) else []


def sol_factor(sol: dict, name: str):
    f = sol.get("factors")
    if isinstance(f, dict):
        return finite(f.get(name))
    return finite(sol.get(name))


def sol_response(sol: dict, name: str, key: str = "mean"):
    r = sol.get("responses")
    if isinstance(r, dict):
        v = r.get(name)
        if isinstance(v, dict):
            return finite(v.get(key))
        return finite(v) if key == "mean" else None
    return finite(sol.get(name)) if key == "mean" else None


def sol_overall(sol: dict):
    d = sol.get("desirability")
    if isinstance(d, dict):
        return finite(d.get("overall"))
    return finite(d)


def _at_entries(piece: JsonPiece | None) -> list[dict]:
    if piece is None:
        return []
    at = piece.data.get("at")
    if isinstance(at, dict):
        at = [at]
    return [a for a in at if isinstance(a, dict)] if isinstance(at, list) else []


def flags_text(flags) -> str:
    """'on_bound: twist_rad_s=high; outside_design' from an optimiser's flags mapping."""
    if not isinstance(flags, dict):
        return ""
    parts = []
    for k, v in flags.items():
        if isinstance(v, list) and v:
            parts.append(f"{k}: {', '.join(map(str, v))}")
        elif v is True:
            parts.append(k)
    return "; ".join(parts)


def optimum_table(study: Study) -> Table | None:
    """Table 10 next to the best solution each optimisation found."""
    t10 = paper_table("table10_optimum.csv")
    pieces = [(PAPER_FIT_LABEL, study.paper_optimise), (OUR_FIT_LABEL, study.optimise)]
    pieces = [(lbl, p) for lbl, p in pieces if p is not None]
    if t10 is None:
        return None
    prow = t10.iloc[0]
    best = [(solutions(p) or [None])[0] for _, p in pieces]
    rows = []
    for col in t10.columns:
        kind = "factor" if col in FACTOR_LABELS or col not in RESPONSE_LABELS else "response"
        ours = [(sol_factor(b, col) if kind == "factor" else sol_response(b, col)) if b else None for b in best]
        note = misprints.listed("table10_optimum", "", col)
        rows.append(tuple([Cell(label(col))] + _compare_cells(prow[col], ours, paper_cls="misprint" if note else "",
                                                              paper_title=note)))
    rows.append(tuple([Cell("overall desirability D"), Cell("—", "num missing")] +
                      sum(([num_cell(sol_overall(b)) if b else Cell("—", "num missing"), Cell("", "num")]
                           for b in best), [])))
    notes = ["Do not expect the optimum to land on Table 10's point: see rsm/data/bao2024/README.md "
             "(the paper's point is not the maximum of the desirability of its own fitted models)."]
    for lbl, p in [(PAPER_FIT_LABEL, study.paper_optimise), (OUR_FIT_LABEL, study.optimise)]:
        if p is None:
            notes.append(f"Missing: the optimisation of {'the ' if lbl.startswith('refit') else ''}{lbl} "
                         f"({'reports/paper_optimise.json' if lbl.startswith('refit') else 'reports/optimise.json'}).")
        elif not solutions(p):
            notes.append(f"The optimisation of {lbl} lists no solution.")
    for (lbl, p), b in zip(pieces, best):
        text = flags_text(b.get("flags")) if isinstance(b, dict) else ""
        if text:
            notes.append(f"Best solution ({lbl}): {text}.")
    return Table("Optimum: Table 10 next to the best desirability solutions",
                 ("", "Table 10") + tuple(sum(([lbl, "Δ"] for lbl, _ in pieces), [])), tuple(rows),
                 notes=tuple(notes), key="optimum")


def table10_point_table(study: Study) -> Table | None:
    """The paper's Table 10 point evaluated with each fitted model (and the optimiser's ``--at``)."""
    t10 = paper_table("table10_optimum.csv")
    if t10 is None:
        return None
    prow = t10.iloc[0]
    from ..fit.model import load_models
    rows = []
    for s in fit_sources(study):
        try:
            models = load_models(s.piece.path)
        except Exception as exc:  # a fit without a readable model still reports its tables
            rows.append(tuple([Cell(s.label), Cell(f"model unreadable: {exc}", "missing")]))
            continue
        cells = [Cell(s.label)]
        for r in RESPONSES:
            m = models.get(r)
            if m is None:
                cells += [Cell("—", "num missing")] * 4
                continue
            x = np.array([[float(prow[f.name]) for f in m.factors]])
            pred = m.predict_intervals(x)
            note = misprints.listed("table10_optimum", "", r)
            cells += _compare_cells(prow[r], [float(pred.mean[0])], paper_cls="misprint" if note else "",
                                    paper_title=note)
            cells.append(Cell(f"{fmt(pred.pi_low[0])} … {fmt(pred.pi_high[0])}", "num"))
        rows.append(tuple(cells))
    for lbl, p in ((PAPER_FIT_LABEL, study.paper_optimise), (OUR_FIT_LABEL, study.optimise)):
        for at in _at_entries(p):
            cells = [Cell(f"optimiser --at ({lbl})")]
            for r in RESPONSES:
                note = misprints.listed("table10_optimum", "", r)
                cells += _compare_cells(prow[r], [sol_response(at, r)], paper_cls="misprint" if note else "",
                                        paper_title=note)
                lo, hi = sol_response(at, r, "pi_low"), sol_response(at, r, "pi_high")
                cells.append(Cell(f"{fmt(lo)} … {fmt(hi)}" if lo is not None else "—", "num"))
            d = sol_overall(at)
            cells.append(num_cell(d))
            rows.append(tuple(cells))
    if not rows:
        return None
    width = max(len(r) for r in rows)
    rows = [r + (Cell("", "num"),) * (width - len(r)) for r in rows]
    point = ", ".join(f"{label(f)} = {fmt(prow[f])}" for f in ("angle_deg", "pull_mm_s", "twist_rad_s"))
    cols = ("model", "Table 10", "predicted", "Δ", "95% PI", "Table 10", "predicted", "Δ", "95% PI")
    groups = [("", 1), (label("force_N"), 4), (label("time_s"), 4)]
    if width > len(cols):
        cols += ("D",)
        groups.append(("", 1))
    return Table(f"Table 10's point ({point}) evaluated with each model", cols, tuple(rows), tuple(groups),
                 key="table10-point")


def solutions_table(piece: JsonPiece | None, lbl: str, limit: int = 5) -> Table | None:
    sols = solutions(piece)
    if not sols:
        return None
    factors = [k for k in (sols[0].get("factors") or {})] if isinstance(sols[0].get("factors"), dict) else []
    responses = [k for k in (sols[0].get("responses") or {})] if isinstance(sols[0].get("responses"), dict) else []
    rows = []
    for i, s in enumerate(sols[:limit], 1):
        cells = [Cell(str(i), "num")] + [num_cell(sol_factor(s, f)) for f in factors]
        cells += [num_cell(sol_response(s, r)) for r in responses]
        cells.append(num_cell(sol_overall(s)))
        cells.append(Cell(flags_text(s.get("flags"))))
        rows.append(tuple(cells))
    cols = ("#",) + tuple(label(f) for f in factors) + tuple(label(r) for r in responses) + ("D", "flags")
    return Table(f"Desirability solutions ({lbl}), best first", cols, tuple(rows), key=f"solutions-{lbl}")


# --------------------------------------------------------------------------- validation / diagnosis
_PAPER_KEYS = ("paper", "measured", "reference", "paper_value", "measured_value", "reference_value", "expected")
_OURS_KEYS = ("ours", "simulated", "model", "value", "our_value", "computed", "solver")


def generic_tables(data, title: str, key: str) -> list[Table]:
    """Every list of flat records in a JSON document as a table; where a record has a paper value
    and ours, the relative difference is added next to them."""
    found: list[tuple[str, list[dict]]] = []

    def walk(node, path):
        if isinstance(node, list) and node and all(isinstance(x, dict) for x in node):
            flat = [x for x in node if all(not isinstance(v, (dict, list)) for v in x.values())]
            if len(flat) == len(node):
                found.append((path, node))
                return
        if isinstance(node, dict):
            for k, v in node.items():
                if k in ("command",):
                    continue
                walk(v, f"{path}.{k}" if path else k)
        elif isinstance(node, list):
            for i, v in enumerate(node):
                if isinstance(v, (dict, list)):
                    walk(v, f"{path}[{i}]")

    walk(data, "")
    tables = []
    for path, records in found:
        cols: list[str] = []
        for r in records:
            cols += [k for k in r if k not in cols]
        pk = next((k for k in _PAPER_KEYS if k in cols), None)
        ok = next((k for k in _OURS_KEYS if k in cols and k != pk), None)
        out_cols = list(cols)
        if pk and ok:
            out_cols.insert(max(out_cols.index(pk), out_cols.index(ok)) + 1, "Δ")
        rows = []
        for r in records:
            cells = []
            for c in out_cols:
                if c == "Δ":
                    cells.append(diff_cell(finite(r.get(ok)), finite(r.get(pk))))
                    continue
                v = r.get(c)
                if isinstance(v, bool):
                    cells.append(Cell("yes" if v else "no", "ok" if v else "miss"))
                elif finite(v) is not None and not isinstance(v, str):
                    cells.append(num_cell(v))
                else:
                    cells.append(text_cell(v))
            rows.append(tuple(cells))
        tables.append(Table(f"{title}: {path}" if path else title, tuple(out_cols), tuple(rows),
                            key=f"{key}-{path or 'table'}"))
    return tables


def diagnosis_blocks(piece: JsonPiece | None) -> list[tuple[str, dict]]:
    """(label, block) for each part of a diagnose JSON that has error_before/error_after
    (the top level for one response, or one per response)."""
    if piece is None:
        return []
    out = []

    def walk(node, path):
        if isinstance(node, dict):
            if "error_before" in node or "error_after" in node:
                name = node.get("response")
                out.append((name if isinstance(name, str) and name else path, node))
                return
            for k, v in node.items():
                walk(v, f"{path}.{k}" if path else k)
        elif isinstance(node, list):
            for i, v in enumerate(node):
                lbl = v.get("response") if isinstance(v, dict) and isinstance(v.get("response"), str) else f"{path}[{i}]"
                walk(v, lbl)

    walk(piece.data, "")
    return out


def diagnosis_error_table(blocks: list[tuple[str, dict]]) -> Table | None:
    if not blocks:
        return None
    rows = []
    for lbl, b in blocks:
        before, after = b.get("error_before") or {}, b.get("error_after") or {}
        for metric in ("rmse", "cv_rmse", "press"):
            bv, av = finite(before.get(metric)), finite(after.get(metric))
            rows.append((Cell(lbl or "response"), Cell(metric), num_cell(bv), num_cell(av), diff_cell(av, bv)))
    return Table("Closed-loop diagnosis: error before and after adding the effects found",
                 ("response", "error", "before", "after", "change"), tuple(rows), key="diagnose-error")


def diagnosis_effects_table(blocks: list[tuple[str, dict]]) -> Table | None:
    rows = []
    for lbl, b in blocks:
        for e in b.get("effects") or []:
            if not isinstance(e, dict):
                continue
            est = e.get("estimate")
            ci = e.get("ci") or [e.get("ci_low"), e.get("ci_high")]
            ci_text = (f"{fmt(finite(ci[0]))} … {fmt(finite(ci[1]))}"
                       if isinstance(ci, (list, tuple)) and len(ci) == 2 and finite(ci[0]) is not None else "—")
            rows.append((Cell(lbl or "response"), Cell(str(e.get("kind", ""))), Cell(str(e.get("label", ""))),
                         num_cell(finite(est)), Cell(ci_text, "num"), Cell(fmt_p(finite(e.get("p_adjusted"))), "num"),
                         num_cell(finite(e.get("selection_frequency")), 3)))
        if not (b.get("effects") or []):
            rows.append((Cell(lbl or "response"), Cell("—"), Cell("no effect added"), Cell("", "num"),
                         Cell("", "num"), Cell("", "num"), Cell("", "num")))
    if not rows:
        return None
    return Table("Effects added by the diagnosis", ("response", "kind", "effect", "estimate", "95% CI",
                                                    "p (Holm)", "selected in folds"), tuple(rows),
                 key="diagnose-effects")


def diagnosis_optimum_table(piece: JsonPiece | None) -> Table | None:
    """The optimum under the base and the corrected models (``rsm diagnose --goal``), next to
    Table 10."""
    opt = piece.data.get("optimum") if piece is not None else None
    if not isinstance(opt, dict) or not isinstance(opt.get("base"), dict) or not isinstance(opt.get("corrected"), dict):
        return None
    t10 = paper_table("table10_optimum.csv")
    prow = t10.iloc[0] if t10 is not None else None
    base, corr = opt["base"], opt["corrected"]
    names = list(base.get("factors") or {})
    responses = list(base.get("predicted") or {})
    rows = []
    for n in names + responses:
        kind = "factors" if n in names else "predicted"
        pv = prow[n] if prow is not None and n in prow.index else None
        note = misprints.listed("table10_optimum", "", n)
        rows.append(tuple([Cell(label(n))] + _compare_cells(pv, [finite((base.get(kind) or {}).get(n)),
                                                                   finite((corr.get(kind) or {}).get(n))],
                                                            paper_cls="misprint" if note else "", paper_title=note)))
    rows.append((Cell("overall desirability D"), Cell("—", "num missing"), num_cell(finite(base.get("desirability"))),
                 Cell("", "num"), num_cell(finite(corr.get("desirability"))), Cell("", "num")))
    notes = tuple(str(n) for n in opt.get("notes") or [])
    return Table("Optimum with the base models and with the corrected models (rsm diagnose)",
                 ("", "Table 10", "base models", "Δ", "corrected models", "Δ"), tuple(rows), notes=notes,
                 key="diagnose-optimum")


# --------------------------------------------------------------------------- rsm validate
def validation_targets_table(piece: JsonPiece | None) -> Table | None:
    """The validation targets: the paper's (or measured) value, ours, Δ, the tolerance and pass."""
    targets = piece.data.get("targets") if piece is not None else None
    if not isinstance(targets, list) or not targets:
        return None
    rows = []
    for t in targets:
        if not isinstance(t, dict):
            continue
        tol = finite(t.get("tolerance"))
        ok = t.get("pass")
        rows.append(tuple([Cell(str(t.get("target", "")))] +
                          _compare_cells(t.get("reference"), [t.get("ours")], tol=tol) +
                          [Cell(str(t.get("unit") or "")), Cell(f"±{100 * tol:.0f}%" if tol is not None else "—", "num"),
                           Cell("pass" if ok else "MISS" if ok is not None else "—", "ok" if ok else "miss")]))
    return Table("Solver validation targets", ("target", "paper", "ours", "Δ", "unit", "tolerance", "result"),
                 tuple(rows), notes=("paper: the measured or simulated value the target names "
                                     "(rsm/data/bao2024/bao2024_measurements.csv, bao2024_simulation_points.csv).",),
                 key="validation-targets")


_PURE_PULL_REFS = (("force_N", "peak force (N)", (("lab_force_N", "lab tensile test (mean)"),
                                                    ("orchard_mean_force_N", "orchard pull (mean)"),
                                                    ("paper_sim_force_N", "paper's ANSYS model"))),
                   ("failure_displacement_mm", "failure displacement (mm)",
                    (("lab_failure_displacement_mm", "lab tensile test (mean)"),
                     ("paper_sim_failure_displacement_mm", "paper's ANSYS model"))))


def validation_pure_pull_table(piece: JsonPiece | None) -> Table | None:
    """Pure pull at 0° and 90°: ours against every measured and simulated value of the paper."""
    pure = piece.data.get("pure_pull") if piece is not None else None
    if not isinstance(pure, list) or not pure:
        return None
    rows = []
    for r in pure:
        if not isinstance(r, dict):
            continue
        for ours_key, qty, refs in _PURE_PULL_REFS:
            for ref_key, what in refs:
                if ref_key in r:
                    rows.append(tuple([Cell(fmt(finite(r.get("angle_deg"))), "num"), Cell(qty), Cell(what)] +
                                      _compare_cells(r.get(ref_key), [r.get(ours_key)])))
    if not rows:
        return None
    return Table("Pure pull (Section 2.5–2.6): ours against the paper's measurements and simulations",
                 ("angle (°)", "quantity", "paper's value from", "paper", "ours", "Δ"), tuple(rows),
                 key="validation-pure-pull")


def validation_table6_summary(piece: JsonPiece | None) -> Table | None:
    t6 = piece.data.get("table6") if piece is not None else None
    summ = t6.get("summary") if isinstance(t6, dict) else None
    if not isinstance(summ, dict):
        return None
    rows = []
    for resp, sm in summ.items():
        if isinstance(sm, dict):
            rr = finite(sm.get("rms_relative"))
            rows.append((Cell(label(resp)), num_cell(sm.get("n")), num_cell(finite(sm.get("rms"))),
                         Cell(f"{100 * rr:.1f}%" if rr is not None else "—", "num"),
                         num_cell(finite(sm.get("signed_at_max", sm.get("max_abs")))),
                         num_cell(sm.get("max_at_order"))))
    return Table(f"Table 6 runs, ours − paper ({t6.get('source', '')})",
                 ("response", "runs compared", "RMS difference", "RMS relative difference", "largest difference",
                  "at run"), tuple(rows), key="validation-table6",
                 notes=("The run-by-run comparison is the design table of section 2.",))
