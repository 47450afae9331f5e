"""The solver calibrated on the measurements (`rsm calibrate`): what the loop added, its error per
measured quantity, and Table 6 beside our 36 runs on the uncalibrated and on the calibrated solver."""
from __future__ import annotations

import numpy as np

from .. import compare
from ..bao2024 import FACTORS, RESPONSES, label, paper_table
from ..blocks import Cell, Paragraph, Section, Table
from ..context import ReportStudy
from ...format import finite, number, rel_diff
from ..table import num_cell
from ._demo_files import any_present, frame, json_piece

ORDER = 92


def calibration_paragraphs(cal) -> list[Paragraph]:
    """What the loop added, found ambiguous and rejected, in words."""
    d = cal.data
    added = [str(e.get("effect") or e.get("name")) if isinstance(e, dict) else str(e) for e in d.get("effects_added") or []]
    ambiguous = [" / ".join(map(str, g)) for g in d.get("ambiguous") or []]
    cands = d.get("candidates") or []
    names = [c.get("name", str(c)) if isinstance(c, dict) else str(c) for c in cands]
    params = d.get("parameters") or {}
    out = [Paragraph(
        f"Calibrated on `{d.get('data')}` ({d.get('fidelity')} fidelity) with the candidate effects "
        f"{', '.join(names) or '—'}: added {', '.join(added) or 'none'}"
        + (f" ({', '.join(f'{k} = {number(v)}' for k, v in params.items())})" if params else "")
        + (f"; ambiguous (explain the residuals equally within noise): {'; '.join(ambiguous)}" if ambiguous else "")
        + f". Solves: {', '.join(f'{k} {v}' for k, v in (d.get('solves') or {}).items())}.")]
    out.append(Paragraph(
        "The calibration sees only the measurements (rsm/data/bao2024/bao2024_measured.csv: lab, orchard and "
        "chuck), never Table 6, 10 or 11. The calibrated parameters, with the chuck's setup folded in (the rig that "
        "imitates the robot's claw), are results/bao2024_calibrated.toml, which the calibrated runs and the "
        "retention study read with `--params`."))
    return out


def calibration_error_table(cal) -> Table | None:
    rows = []
    for r in cal.data.get("residuals") or []:
        measured, before, after = finite(r.get("measured")), finite(r.get("before")), finite(r.get("heldout_after"))
        cells = [Cell(str(r.get("group", ""))), Cell(label(str(r.get("quantity", ""))))]
        cells += [num_cell(r.get(f)) for f in FACTORS]
        cells.append(num_cell(measured))
        for v in (before, after):
            d = rel_diff(v, measured)
            cells += [num_cell(v), Cell("—" if d is None else f"{100 * d:+.1f}%", "num")]
        rows.append(tuple(cells))
    if not rows:
        return None
    cols = ("group", "quantity") + tuple(label(f) for f in FACTORS) + (
        "measured", "uncalibrated", "Δ", "calibrated (held out)", "Δ")
    return Table("The solver against the measurements, before and after the calibration", cols, tuple(rows),
                 notes=("Calibrated: the held-out prediction (leave the row's group out), as the loop scores it.",),
                 key="calibration-errors")


def runs_table(uncal, cal) -> tuple[Table, dict]:
    """Table 6 beside our runs on the uncalibrated and the calibrated solver, and the RMS relative
    difference of each against Table 6."""
    paper = paper_table("table6_runs.csv")
    factors = list(FACTORS)
    sources = [("uncalibrated", uncal), ("calibrated", cal)]
    matches = {k: (compare.match_rows(paper, f, factors) if f is not None else [None] * len(paper))
               for k, f in sources}
    diffs = {(k, r): [] for k, _ in sources for r in RESPONSES}
    rows = []
    for i, (_, prow) in enumerate(paper.iterrows()):
        cells = [Cell(str(int(prow["order"])), "num")] + [num_cell(prow[f]) for f in factors]
        outcome = []
        for r in RESPONSES:
            cells.append(num_cell(prow[r]))
            for k, f in sources:
                j = matches[k][i]
                row = f.iloc[j] if j is not None else None
                ok = row is not None and compare.status_of(row) == "ok" and r in row.index
                v = finite(row[r]) if ok else None
                d = rel_diff(v, prow[r])
                cells += [num_cell(v), Cell("—" if d is None else f"{100 * d:+.1f}%", "num")]
                if d is not None:
                    diffs[(k, r)].append(d)
                if r == RESPONSES[0] and row is not None:
                    outcome.append(str(row.get("outcome", "")) if ok else compare.status_of(row))
        cells.append(Cell(" / ".join(outcome) or "—"))
        rows.append(tuple(cells))
    summary = {f"{k}_{r}_rms_rel": float(np.sqrt(np.mean(np.square(v)))) for (k, r), v in diffs.items() if v}
    notes = tuple(f"{label(r)}: RMS relative difference from Table 6 {100 * summary[f'uncalibrated_{r}_rms_rel']:.1f}% "
                  f"uncalibrated, {100 * summary[f'calibrated_{r}_rms_rel']:.1f}% calibrated."
                  for r in RESPONSES if f"uncalibrated_{r}_rms_rel" in summary and f"calibrated_{r}_rms_rel" in summary)
    cols = ("run",) + tuple(label(f) for f in factors)
    groups = [("", 1 + len(factors))]
    for r in RESPONSES:
        cols += ("Table 6", "uncal.", "Δ", "cal.", "Δ")
        groups.append((label(r), 5))
    cols += ("outcome (uncal. / cal.)",)
    groups.append(("", 1))
    return Table("Table 6 beside our runs on the uncalibrated and the calibrated solver", cols, tuple(rows),
                 tuple(groups), notes, key="calibrated-runs"), summary


def diagnosis_paragraph(piece) -> Paragraph | None:
    """What `rsm diagnose` added to the calibrated runs' models, per response."""
    parts = []
    for name, b in compare.diagnosis_blocks(piece):
        added = [str(e.label) for e in b.effects]
        before, after = finite(b.error_before.cv_rmse), finite(b.error_after.cv_rmse)
        outliers = [str(o.run) for o in b.outliers]
        parts.append(f"{label(name.split('.')[-1])}: " + (f"added {', '.join(added)}" if added else "nothing added")
                     + (f", run(s) {', '.join(outliers)} left out as outlying" if outliers else "")
                     + f"; cross-validated RMSE {number(before)} → {number(after)}")
    if not parts:
        return None
    return Paragraph("Closed loop on the calibrated runs (`rsm diagnose`, reports/calibrated_diagnose.json): "
                     + "; ".join(parts) + ".")


def build(study: ReportStudy) -> Section | None:
    if not study.paper and not any_present(study, ("calibrate", "calibrated_results", "calibrated_diagnose")):
        return None
    blocks: list = []
    cal, missing = json_piece(study, "calibrate", "the calibration")
    blocks += missing
    if cal is not None:
        blocks += study.safe(calibration_paragraphs, cal, what="calibration summary", default=[])
        t = study.safe(calibration_error_table, cal, what="calibration errors")
        if t is not None:
            blocks.append(t)
    uncal = study.files.results.frame if study.files.results is not None else None
    blocks += study.missing("results", "our solver's results (uncalibrated)")
    calibrated, missing = frame(study, "calibrated_results", "the runs on the calibrated solver")
    blocks += missing
    if calibrated is not None:
        got = study.safe(runs_table, uncal, calibrated, what="Table 6 beside both solvers")
        if got is not None:
            blocks.append(got[0])
        diag, missing = json_piece(study, "calibrated_diagnose", "the diagnosis of the calibrated runs")
        blocks += missing
        par = study.safe(diagnosis_paragraph, diag, what="calibrated diagnosis") if diag is not None else None
        if par is not None:
            blocks.append(par)
    return Section("calibrated_runs", "The calibrated solver: measurements and the 36 runs", tuple(blocks))
