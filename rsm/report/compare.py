"""Paper-versus-ours tables. Each comparison shows the paper's value, ours and the relative
difference; the paper's values come from rsm/data/bao2024/, ours from the study's typed results
(``JsonPiece.result``: FitResult, OptimisationRecord, DiagnoseDocument, SolverValidation).

Two kinds of "ours": the refit of the paper's own Table 6 (tests the statistics) and the fit of
our solver's runs (tests the solver). Both are compared with the printed tables.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..format import STAT_LABELS, finite, number, p_value, rel_diff
from ..terms import term_label
from . import misprints
from .bao2024 import (ANOVA_TABLE_IDS, EQUATION_IDS, FACTOR_LABELS, FACTORS, OUR_FIT_LABEL, PAPER_ANOVA,
                      PAPER_EQUATIONS, PAPER_FIT_LABEL, RESPONSE_LABELS, RESPONSES, label, paper_table)
from .blocks import Cell, Table
from .load import JsonPiece, Study
from .table import diff_cell, num_cell, text_cell


# --------------------------------------------------------------------------- fits
@dataclass(frozen=True)
class FitSource:
    """One fit of the study under the name the report gives it ("refit of Table 6", "our runs"):
    ``fit`` is the typed :class:`~rsm.fit.FitResult`, ``piece`` the file it was read from."""

    label: str
    piece: JsonPiece

    @property
    def fit(self):
        return self.piece.result

    @property
    def factor_names(self) -> list[str]:
        return [f.name for f in self.fit.factors]

    def response(self, name: str):
        """The :class:`~rsm.fit.ols.ResponseFit` of ``name``, or None when this fit has no such response."""
        return self.fit.responses.get(name)

    @property
    def responses(self) -> list[str]:
        return list(self.fit.responses)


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


def responses_of(study: Study) -> list[str]:
    """The paper's two responses first, then any other response a fit of the study has."""
    out = list(RESPONSES)
    for src in fit_sources(study):
        out += [r for r in src.responses if r not in out]
    return out


def anova_rows(source: FitSource, response: str) -> dict:
    """The ANOVA rows of one fit's response by the reference files' names ('model', 'angle_deg^2')."""
    r = source.response(response)
    out = {}
    for row in r.anova if r is not None else ():
        key = term_label(row.term, source.factor_names) if row.term is not None else norm_source(row.source)
        out.setdefault(key, row)
    return out


def coefficient_rows(source: FitSource, response: str, units: str) -> dict:
    """The coefficients (``units`` "coded" or "actual") by term label ('intercept', 'angle_deg:pull_mm_s')."""
    r = source.response(response)
    out = {}
    for c in (r.coded if units == "coded" else r.actual) if r is not None else ():
        out.setdefault(term_label(c.term, source.factor_names), c)
    return out


# --------------------------------------------------------------------------- comparison helpers
def _compare_cells(paper_value, ours_values: list, tol: float | None = None, sig: int = 4,
                   paper_cls: str = "", paper_title: str = "", is_p: bool = False) -> list[Cell]:
    """[paper, ours1, Δ1, ours2, Δ2, ...]; p-values printed as bounds ('<0.0001') are compared as bounds."""
    bound = misprints._bound(paper_value) if isinstance(paper_value, str) else None
    if is_p:
        pc = Cell(str(paper_value).replace("<", "< ") if bound else p_value(finite(paper_value)),
                  ("num " + paper_cls).strip(), paper_title)
    else:
        pv = finite(paper_value)
        pc = Cell(number(pv, sig) if pv is not None else (str(paper_value) if paper_value not in (None, "")
                                                        and not _is_nan(paper_value) else "—"),
                  ("num " + paper_cls).strip(), paper_title)
    cells = [pc]
    for ours in ours_values:
        o = finite(ours)
        cells.append(Cell(p_value(o) if is_p else number(o, sig), "num" if o is not None else "num missing"))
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
    return Table("Our runs not at a setting of Table 6", tuple(cols), runs_rows(frame, cols, rest), key="extra-runs")


def runs_rows(frame: pd.DataFrame, cols: list[str], indices) -> tuple[tuple[Cell, ...], ...]:
    """The rows ``indices`` of a design or results table as report cells, numbers as numbers."""
    rows = []
    for i in indices:
        row = frame.iloc[i]
        rows.append(tuple(num_cell(row[c]) if isinstance(row[c], (int, float, np.number)) else text_cell(row[c])
                          for c in cols))
    return tuple(rows)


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
                note = misprints.listed(ANOVA_TABLE_IDS.get(response, ""), key, col, response) or flagged.get((key, col), "")
            pv = prow[col] if prow is not None else None
            cells += _compare_cells(pv, [getattr(rows.get(key), col, None) for rows in ours_rows], is_p=is_p,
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


def _paper_row(name: str, response: str) -> tuple[pd.DataFrame | None, pd.Series | None]:
    """(the paper's table ``name``, its row of ``response`` or None)."""
    paper = paper_table(name)
    if paper is not None and response in set(paper["response"]):
        return paper, paper[paper["response"] == response].iloc[0]
    return paper, None


def fit_statistics_table(study: Study, response: str) -> Table | None:
    _, prow = _paper_row("fit_statistics.csv", response)
    sources = fit_sources(study)
    if prow is None and not sources:
        return None
    rows = []
    for stat, text in STAT_LABELS.items():
        note = misprints.listed(ANOVA_TABLE_IDS.get(response, ""), "fit", stat, response)
        pv = prow[stat] if prow is not None and stat in prow.index else None
        ours = [getattr(s.response(response).fit, stat) if s.response(response) is not None else None
                for s in sources]
        rows.append(tuple([Cell(text)] + _compare_cells(pv, ours, paper_cls="misprint" if note else "",
                                                        paper_title=note)))
    _, printed = PAPER_ANOVA.get(response, ("", "paper"))
    return Table(f"Fit statistics for {label(response)}", ("statistic", printed) + tuple(_ours_headers(sources)),
                 tuple(rows), notes=("Marked cells (†) are misprints listed in rsm/data/bao2024/README.md.",),
                 key=f"fitstats-{response}")


def coefficient_table(study: Study, response: str) -> Table | None:
    paper, prow = _paper_row("equations_actual.csv", response)
    sources = fit_sources(study)
    if prow is None and not sources:
        return None
    terms = [c for c in paper.columns if c != "response"] if paper is not None else []
    ours_rows = [coefficient_rows(s, response, "actual") for s in sources]
    for rows in ours_rows:
        terms += [k for k in rows if k not in terms]
    out = []
    for t in terms:
        note = misprints.listed(EQUATION_IDS.get(response, ""), t, "estimate", response)
        pv = prow[t] if prow is not None and t in prow.index else None
        ours = [getattr(rows.get(t), "estimate", None) for rows in ours_rows]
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
            c = rows.get(t)
            cells += [num_cell(finite(getattr(c, "estimate", None))), num_cell(finite(getattr(c, "se", None))),
                      num_cell(finite(getattr(c, "vif", None)), 3)]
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
        r = s.response(response)
        if r is not None:
            out += [(s.label, units, r.equation(units)) for units in ("coded", "actual")]
    return out


# --------------------------------------------------------------------------- optimisation
def solutions(piece: JsonPiece | None) -> list:
    """The optimisation's solutions (typed :class:`~rsm.optimise.result.Solution`), best first."""
    return list(piece.result.solutions) if piece is not None else []


def sol_factor(sol, name: str) -> float | None:
    return finite(sol.factors.get(name))


def sol_response(sol, name: str, key: str = "mean") -> float | None:
    """A solution's predicted ``name``: its ``key`` ("mean", "pi_low", "pi_high", ...)."""
    return finite(getattr(sol.responses.get(name), key, None))


def sol_overall(sol) -> float | None:
    return finite(sol.overall)


def _at_entries(piece: JsonPiece | None) -> list:
    return [a.solution for a in piece.result.at] if piece is not None else []


def flags_text(sol) -> str:
    """'on_bound: twist_rad_s=high; outside_design' from a solution's flags."""
    parts = []
    for k, v in sol.to_dict()["flags"].items():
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
        note = misprints.listed("table10", "optimum", col)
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
        text = flags_text(b) if b is not None else ""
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
    rows = []
    for s in fit_sources(study):
        models = s.fit.models
        cells = [Cell(s.label)]
        for r in RESPONSES:
            m = models.get(r)
            if m is None or not all(f.name in prow.index for f in m.factors):   # no model, or one over other factors
                cells += [Cell("—", "num missing")] * 4
                continue
            x = np.array([[float(prow[f.name]) for f in m.factors]])
            pred = m.predict_intervals(x)
            note = misprints.listed("table10", "optimum", r)
            cells += _compare_cells(prow[r], [float(pred.mean[0])], paper_cls="misprint" if note else "",
                                    paper_title=note)
            cells.append(Cell(f"{number(pred.pi_low[0])} … {number(pred.pi_high[0])}", "num"))
        rows.append(tuple(cells))
    for lbl, p in ((PAPER_FIT_LABEL, study.paper_optimise), (OUR_FIT_LABEL, study.optimise)):
        for at in _at_entries(p):
            cells = [Cell(f"optimiser --at ({lbl})")]
            for r in RESPONSES:
                note = misprints.listed("table10", "optimum", r)
                cells += _compare_cells(prow[r], [sol_response(at, r)], paper_cls="misprint" if note else "",
                                        paper_title=note)
                lo, hi = sol_response(at, r, "pi_low"), sol_response(at, r, "pi_high")
                cells.append(Cell(f"{number(lo)} … {number(hi)}" if lo is not None else "—", "num"))
            d = sol_overall(at)
            cells.append(num_cell(d))
            rows.append(tuple(cells))
    if not rows:
        return None
    width = max(len(r) for r in rows)
    rows = [r + (Cell("", "num"),) * (width - len(r)) for r in rows]
    point = ", ".join(f"{label(f)} = {number(prow[f])}" for f in ("angle_deg", "pull_mm_s", "twist_rad_s"))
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
    factors, responses = list(sols[0].factors), list(sols[0].responses)
    rows = []
    for i, s in enumerate(sols[:limit], 1):
        cells = [Cell(str(i), "num")] + [num_cell(sol_factor(s, f)) for f in factors]
        cells += [num_cell(sol_response(s, r)) for r in responses]
        cells.append(num_cell(sol_overall(s)))
        cells.append(Cell(flags_text(s)))
        rows.append(tuple(cells))
    cols = ("#",) + tuple(label(f) for f in factors) + tuple(label(r) for r in responses) + ("D", "flags")
    return Table(f"Desirability solutions ({lbl}), best first", cols, tuple(rows), key=f"solutions-{lbl}")


# --------------------------------------------------------------------------- validation / diagnosis
# a record's paper value and ours, by the names a record may give them
_PAPER_KEYS = ("paper", "measured", "reference", "paper_value", "measured_value", "reference_value", "expected")
_OURS_KEYS = ("ours", "simulated", "model", "value", "our_value", "computed", "solver")


def records_table(records: list[dict], title: str, key: str) -> Table:
    """Flat records as a table, one column per key; where a record has a paper value and ours, the
    relative difference is added next to them."""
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
    return Table(title, tuple(out_cols), tuple(rows), key=key)


def frame_table(frame: pd.DataFrame, title: str, key: str) -> Table:
    """A result's table (its ``to_frame()``) as a report table; missing values show as '—'."""
    records = [{k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in row.items()}
               for row in frame.to_dict("records")]
    return records_table(records, title, key)


def diagnosis_blocks(piece: JsonPiece | None) -> list[tuple[str, object]]:
    """(response, :class:`~rsm.diagnose.result.Diagnosis`) for each response of a diagnosis file."""
    if piece is None:
        return []
    return [(d.response, d) for d in piece.result.diagnoses]


def diagnosis_error_table(blocks: list[tuple[str, object]]) -> Table | None:
    if not blocks:
        return None
    rows = []
    for lbl, d in blocks:
        for metric in ("rmse", "cv_rmse", "press"):
            bv, av = finite(getattr(d.error_before, metric)), finite(getattr(d.error_after, metric))
            rows.append((Cell(lbl or "response"), Cell(metric), num_cell(bv), num_cell(av), diff_cell(av, bv)))
    return Table("Closed-loop diagnosis: error before and after adding the effects found",
                 ("response", "error", "before", "after", "change"), tuple(rows), key="diagnose-error")


def diagnosis_effects_table(blocks: list[tuple[str, object]]) -> Table | None:
    rows = []
    for lbl, d in blocks:
        for e in d.effects:
            one = e.coefficients[0] if len(e.coefficients) == 1 else None   # a term, covariate or drift
            ci = (finite(one.ci_low), finite(one.ci_high)) if one is not None else (None, None)
            ci_text = f"{number(ci[0])} … {number(ci[1])}" if ci[0] is not None else "—"
            rows.append((Cell(lbl or "response"), Cell(e.kind), Cell(e.label),
                         num_cell(finite(one.estimate) if one is not None else None), Cell(ci_text, "num"),
                         Cell(p_value(finite(e.p_adjusted)), "num"), num_cell(finite(e.selection_frequency), 3)))
        if not d.effects:
            rows.append((Cell(lbl or "response"), Cell("—"), Cell("no effect added"), Cell("", "num"),
                         Cell("", "num"), Cell("", "num"), Cell("", "num")))
    if not rows:
        return None
    return Table("Effects added by the diagnosis", ("response", "kind", "effect", "estimate", "95% CI",
                                                    "p (Holm)", "selected in folds"), tuple(rows),
                 key="diagnose-effects")


def diagnosis_optimum_table(piece: JsonPiece | None, paper: bool = True) -> Table | None:
    """The optimum under the base and the corrected models (``rsm diagnose --goal``), next to
    Table 10 (with ``paper``; else the corrected one beside the base one)."""
    opt = piece.result.optimum if piece is not None else None
    if opt is None:
        return None
    base, corr = opt.base, opt.corrected
    names = list(base.get("factors") or {})
    responses = list(base.get("predicted") or {})
    if not paper:
        rows = []
        for n in names + responses + ["desirability"]:
            kind = "factors" if n in names else "predicted"
            b, c = ((finite(base.get(n)), finite(corr.get(n))) if n == "desirability" else
                    (finite((base.get(kind) or {}).get(n)), finite((corr.get(kind) or {}).get(n))))
            rows.append((Cell("overall desirability D" if n == "desirability" else label(n)), num_cell(b), num_cell(c),
                         diff_cell(c, b)))
        return Table("Optimum with the base models and with the corrected models (rsm diagnose)",
                     ("", "base models", "corrected models", "change"), tuple(rows), notes=opt.notes,
                     key="diagnose-optimum")
    t10 = paper_table("table10_optimum.csv")
    prow = t10.iloc[0] if t10 is not None else None
    rows = []
    for n in names + responses:
        kind = "factors" if n in names else "predicted"
        pv = prow[n] if prow is not None and n in prow.index else None
        note = misprints.listed("table10", "optimum", n)
        rows.append(tuple([Cell(label(n))] + _compare_cells(pv, [finite((base.get(kind) or {}).get(n)),
                                                                   finite((corr.get(kind) or {}).get(n))],
                                                            paper_cls="misprint" if note else "", paper_title=note)))
    rows.append((Cell("overall desirability D"), Cell("—", "num missing"), num_cell(finite(base.get("desirability"))),
                 Cell("", "num"), num_cell(finite(corr.get("desirability"))), Cell("", "num")))
    return Table("Optimum with the base models and with the corrected models (rsm diagnose)",
                 ("", "Table 10", "base models", "Δ", "corrected models", "Δ"), tuple(rows), notes=opt.notes,
                 key="diagnose-optimum")


# --------------------------------------------------------------------------- rsm validate
def validation_targets_table(validation) -> Table | None:
    """The validation targets (a SolverValidation's): the paper's (or measured) value, ours, Δ,
    the tolerance and pass."""
    if not validation.targets:
        return None
    rows = []
    for t in validation.targets:
        tol, ok = t.tolerance, t.passed
        rows.append(tuple([Cell(t.target)] + _compare_cells(t.reference, [t.ours], tol=tol) +
                          [Cell(t.unit), Cell(f"±{100 * tol:.0f}%" if tol is not None else "—", "num"),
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


def validation_pure_pull_table(validation) -> Table | None:
    """Pure pull at 0° and 90°: ours against every measured and simulated value of the paper."""
    rows = []
    for r in validation.pure_pull:
        for ours_key, qty, refs in _PURE_PULL_REFS:
            for ref_key, what in refs:
                if ref_key in r:
                    rows.append(tuple([Cell(number(finite(r.get("angle_deg"))), "num"), Cell(qty), Cell(what)] +
                                      _compare_cells(r.get(ref_key), [r.get(ours_key)])))
    if not rows:
        return None
    return Table("Pure pull (Section 2.5–2.6): ours against the paper's measurements and simulations",
                 ("angle (°)", "quantity", "paper's value from", "paper", "ours", "Δ"), tuple(rows),
                 key="validation-pure-pull")


def validation_table6_summary(validation) -> Table | None:
    if not validation.table6_summary:
        return None
    rows = []
    for resp, sm in validation.table6_summary.items():
        rr = finite(sm.get("rms_relative"))
        rows.append((Cell(label(resp)), num_cell(sm.get("n")), num_cell(finite(sm.get("rms"))),
                     Cell(f"{100 * rr:.1f}%" if rr is not None else "—", "num"),
                     num_cell(finite(sm.get("signed_at_max", sm.get("max_abs")))),
                     num_cell(sm.get("max_at_order"))))
    return Table(f"Table 6 runs, ours − paper ({validation.table6_source})",
                 ("response", "runs compared", "RMS difference", "RMS relative difference", "largest difference",
                  "at run"), tuple(rows), key="validation-table6",
                 notes=("The run-by-run comparison is the design table of section 2.",))
