"""The optima of the uncalibrated and the calibrated study beside Table 10 and the lab's 60°
measurement, the models at those two points, and in words where they agree and why they differ."""
from __future__ import annotations

import numpy as np

from .. import compare
from ..bao2024 import FACTORS, RESPONSES, label, paper_table
from ..blocks import Cell, Paragraph, Section, Table
from ..context import ReportStudy
from ...format import finite, number, rel_diff
from ..table import num_cell
from ._demo_files import any_present, frame, json_piece

ORDER = 94
CHUCK_TOLERANCE = 0.10   # a held-out 60° prediction within 10% of the chuck test counts as reproducing it (issue 13)
TABLE9_LOWER = {"force_N": 5.0, "time_s": 0.7}   # Table 9's lower goal limits, for the words only
PAPER_WINDOW_DEG = (55.0, 65.0)                  # Section 3.2: "between 55 and 65°" (a comparison)


def lab_60deg() -> dict | None:
    """The chuck's 60° pull-and-twist test of Section 3.2 (means of 3) from the measurement file."""
    m = paper_table("measured.csv")
    if m is None:
        return None
    rows = m[m["group"] == "chuck_60deg"]
    if rows.empty:
        return None
    first = rows.iloc[0]
    point = {f: float(first[f]) for f in FACTORS}
    point.update({str(r["quantity"]): float(r["value"]) for _, r in rows.iterrows()})
    return point


def optimisations(study: ReportStudy):
    """(label, JsonPiece or None, twist bound text) of the four optimisations shown."""
    cal, _ = json_piece(study, "calibrated_optimise", "")
    printed, _ = json_piece(study, "calibrated_optimise_printed", "")
    return [("refit of Table 6 (twist 0–3.14)", study.files.paper_optimise),
            ("uncalibrated solver (twist 0–3.14)", study.files.optimise),
            ("calibrated solver (twist 0–3.14)", cal),
            ("calibrated solver (twist 0–1.57, as printed)", printed)]


def optima_table(study: ReportStudy) -> Table:
    t10 = paper_table("table10_optimum.csv")
    rows = []
    if t10 is not None:
        p = t10.iloc[0]
        rows.append((Cell("Table 10 (the paper's optimum)"),) + tuple(num_cell(p[c]) for c in FACTORS + RESPONSES)
                    + (Cell("—", "num"), Cell("")))
    lab = lab_60deg()
    if lab is not None:
        rows.append((Cell("lab, chuck at 60° (Section 3.2, mean of 3)"),)
                    + tuple(num_cell(lab.get(c)) for c in FACTORS + RESPONSES) + (Cell("—", "num"), Cell("")))
    notes = []
    for lbl, piece in optimisations(study):
        sols = compare.solutions(piece)
        if not sols:
            rows.append((Cell(lbl),) + (Cell("—", "num missing"),) * (len(FACTORS) + len(RESPONSES) + 1)
                        + (Cell("missing" if piece is None else "no solution", "missing"),))
            continue
        b = sols[0]
        cells = [Cell(lbl)] + [num_cell(compare.sol_factor(b, f)) for f in FACTORS]
        for r in RESPONSES:
            lo, hi = compare.sol_response(b, r, "pi_low"), compare.sol_response(b, r, "pi_high")
            cells.append(num_cell(compare.sol_response(b, r), title=f"95% PI {number(lo)} … {number(hi)}"))
        cells += [num_cell(compare.sol_overall(b)), Cell(compare.flags_text(b))]
        rows.append(tuple(cells))
        for w in piece.data.get("warnings") or []:
            notes.append(f"{lbl}: {w}")
    cols = ("",) + tuple(label(c) for c in FACTORS + RESPONSES) + ("D", "flags")
    return Table("The optima beside Table 10 and the lab's 60° measurement", cols, tuple(rows),
                 notes=tuple(notes) + ("Optima: Table 9's goals (force 5–15 N and time 0.7–1.3 s, both minimised; "
                                       "angle 0–90°, pull 0–10 mm/s) and the twist bound named; hover a response "
                                       "for its 95% prediction interval.",), key="calibrated-optima")


def _fits(study: ReportStudy):
    cal, _ = json_piece(study, "calibrated_fit", "")
    return [("refit of Table 6", study.files.paper_fit), ("uncalibrated solver", study.files.fit),
            ("calibrated solver", cal)]


def points_table(study: ReportStudy) -> Table | None:
    """Each fitted model at Table 10's point and at the lab's 60° test, against the paper's values."""
    from ...fit.model import load_models

    t10, lab = paper_table("table10_optimum.csv"), lab_60deg()
    points = []
    if t10 is not None:
        points.append(("Table 10", {c: float(t10.iloc[0][c]) for c in FACTORS + RESPONSES}))
    if lab is not None:
        points.append(("lab 60°", lab))
    rows = []
    for lbl, piece in _fits(study):
        if piece is None:
            continue
        models = load_models(piece.path)
        for pname, point in points:
            cells = [Cell(lbl), Cell(pname)]
            for r in RESPONSES:
                m = models.get(r)
                if m is None:
                    cells += [Cell("—", "num missing")] * 3
                    continue
                pred = m.predict_intervals(np.array([[point[f.name] for f in m.factors]]))
                ours, ref = float(pred.mean[0]), point.get(r)
                d = rel_diff(ours, ref)
                cells += [num_cell(ref), num_cell(ours, title=f"95% PI {number(pred.pi_low[0])} … "
                                                              f"{number(pred.pi_high[0])}"),
                          Cell("—" if d is None else f"{100 * d:+.1f}%", "num")]
            rows.append(tuple(cells))
    if not rows:
        return None
    cols = ("model", "point") + sum(((f"{label(r)}: paper", "predicted", "Δ") for r in RESPONSES), ())
    return Table("The fitted models at Table 10's point and at the lab's 60° test", cols, tuple(rows),
                 notes=("Table 10's force and time are the paper's model's; the lab's are measured (Section 3.2).",),
                 key="calibrated-points")


def twist_only_text(study: ReportStudy) -> str:
    """Table 6's twist-only runs (no pull) beside the calibrated solver's at the same settings."""
    paper = paper_table("table6_runs.csv")
    cal, _ = frame(study, "calibrated_results", "")
    if paper is None or cal is None:
        return ""
    twist_only = paper[(paper["pull_mm_s"] == 0) & (paper["twist_rad_s"] > 0)].reset_index(drop=True)
    matches = compare.match_rows(twist_only, cal, list(FACTORS))
    ours = [finite(cal.iloc[j]["force_N"]) for j in matches if j is not None and compare.status_of(cal.iloc[j]) == "ok"]
    ours = [v for v in ours if v is not None]
    if not ours:
        return ""
    return (f" (Table 6's twist-only runs: {number(twist_only['force_N'].min())}–{number(twist_only['force_N'].max())} N; "
            f"the calibrated solver's at the same settings: {number(min(ours))}–{number(max(ours))} N)")


def words(study: ReportStudy) -> list[Paragraph]:
    """Where the optima agree with Table 10 and why they differ, from the numbers shown."""
    t10 = paper_table("table10_optimum.csv")
    out = []
    lo, hi = PAPER_WINDOW_DEG
    for lbl, piece in optimisations(study):
        sols = compare.solutions(piece)
        if not sols:
            continue
        b = sols[0]
        angle, pull, twist = (compare.sol_factor(b, f) for f in FACTORS)
        force, time = (compare.sol_response(b, r) for r in RESPONSES)
        if angle is None:
            continue
        inside = lo <= angle <= hi
        text = (f"{lbl[0].upper() + lbl[1:]}: {number(angle)}°, {number(pull)} mm/s, {number(twist)} rad/s — the angle is "
                f"{'inside' if inside else 'outside'} the paper's 55–65° window"
                + (f" ({number(angle - float(t10.iloc[0]['angle_deg']))}° from Table 10's)" if t10 is not None else ""))
        below = [r for r, v in zip(RESPONSES, (force, time)) if v is not None and v < TABLE9_LOWER[r]]
        d = compare.sol_overall(b)
        if below:
            text += (f"; its predicted {' and '.join(label(r) for r in below)} "
                     f"{'are' if len(below) > 1 else 'is'} below Table 9's lower goal limit, where the desirability "
                     "is already 1")
            if d is not None and d >= 1 - 1e-9:
                text += (", so D = 1 over a region and this point is one of many equally good ones: the goals, "
                         "set for the paper's forces of 5–15 N and times of 0.7–1.3 s, do not rank our solver's "
                         "postures")
        negative = [r for r, v in zip(RESPONSES, (force, time)) if v is not None and v < 0]
        if negative:
            text += (f"; its predicted {' and '.join(label(r) for r in negative)} is negative: the quadratic, not "
                     "the solver (no run is below zero), and the minimising goal rewards it — the point is an "
                     "artefact of the fit at the region's edge")
        out.append(Paragraph(text + "."))
    cal, _ = json_piece(study, "calibrate", "")
    if cal is not None:
        chuck = [r for r in cal.data.get("residuals") or [] if r.get("group") == "chuck_60deg"]
        parts, missed = [], []
        for r in chuck:
            d = rel_diff(finite(r.get("heldout_after")), finite(r.get("measured")))
            if d is not None:
                parts.append(f"{label(str(r.get('quantity')))} {number(r.get('heldout_after'))} against "
                             f"{number(r.get('measured'))} measured ({100 * d:+.0f}%)")
                if abs(d) > CHUCK_TOLERANCE:
                    missed.append(label(str(r.get("quantity"))))
        added = cal.data.get("effects_added") or []
        if parts:
            out.append(Paragraph(
                "Why they differ: the calibrated solver gives the chuck's 60° pull-and-twist test "
                + "; ".join(parts) + ". " + (f"The calibration added {len(added)} effect(s), but " if added else
                                             "The calibration added no effect: ")
                + "the solver's twist turns the fruit about the pull axis and loads the layer far less than the "
                "paper's twist cases" + twist_only_text(study) + ". "
                + (f"No tested effect brings the 60° test's {' and '.join(missed)} within "
                   f"{100 * CHUCK_TOLERANCE:.0f}% of the measurement, and our forces and times stay below Table 9's "
                   "lower goal limits over much of the region, so the goals do not rank the calibrated solver's "
                   "postures either. " if missed else
                   f"The calibrated solver reproduces that test within {100 * CHUCK_TOLERANCE:.0f}%; where its "
                   "optimum still differs, the surfaces around it do. ")
                + "Table 10 is the desirability optimum of the paper's "
                "own ANSYS model; even the refit of its Table 6 does not land on it (section 7)."))
    return out


def build(study: ReportStudy) -> Section | None:
    if not study.paper and not any_present(study, ("calibrated_optimise", "calibrated_optimise_printed")):
        return None
    blocks: list = []
    blocks += study.missing("optimise", "the optimisation of our uncalibrated fit")
    found = []
    for name, what in (("calibrated_optimise", "the calibrated optimisation (twist 0–3.14)"),
                       ("calibrated_optimise_printed", "the calibrated optimisation (twist 0–1.57)")):
        piece, missing = json_piece(study, name, what)
        blocks += missing
        found.append(piece is not None)
    if not any(found):   # the calibrated study is not in this folder: nothing to set beside Table 10
        return Section("calibrated_optima", "Optima: uncalibrated, calibrated and Table 10", tuple(blocks))
    # the models table's calibrated rows come from the calibrated fit: say so when it is not usable
    blocks += json_piece(study, "calibrated_fit", "the calibrated fit (its rows of the models table)")[1]
    for fn, what in ((optima_table, "optima table"), (points_table, "models at Table 10 and 60°")):
        t = study.safe(fn, study, what=what)
        if t is not None:
            blocks.append(t)
    blocks += study.safe(words, study, what="optima in words", default=[])
    return Section("calibrated_optima", "Optima: uncalibrated, calibrated and Table 10", tuple(blocks))
