"""Confirmation runs against each fitted model (`rsm confirm`): the paper verifies its optimum with
the laboratory's 60° pull-and-twist test; here that test (a mean of 3) is set against the
prediction interval for the mean of 3 runs of every model the study fitted."""
from __future__ import annotations

from ...format import number, p_value
from ..bao2024 import OUR_FIT_LABEL, PAPER_FIT_LABEL, label
from ..blocks import Cell, Paragraph, Section, Table
from ..context import ReportStudy
from ..table import num_cell
from ._demo_files import any_present, json_piece

ORDER = 95

# demo file -> the fit it confirms, by the report's name for it (beside the paper, ours is the
# uncalibrated solver's, as in the calibrated sections)
PIECES = (("paper_confirm", PAPER_FIT_LABEL), ("confirm", OUR_FIT_LABEL), ("calibrated_confirm", "calibrated solver"))
PAPER_LABELS = {"confirm": "uncalibrated solver"}


def build(study: ReportStudy) -> Section | None:
    names = [n for n, _ in PIECES]
    if not any_present(study, names) and not study.paper:
        return None
    blocks: list = []
    rows, level = [], None
    for name, lbl in PIECES:
        lbl = PAPER_LABELS.get(name, lbl) if study.paper else lbl
        piece, missing = json_piece(study, name, f"the confirmation of the {lbl} fit")
        if piece is None:
            if study.paper:
                blocks += missing
            continue
        level = level or piece.data.get("interval")
        for r in piece.data.get("rows") or []:
            point = ", ".join(f"{label(k)} {number(v)}" for k, v in (r.get("point") or {}).items())
            confirmed = bool(r.get("confirmed"))
            rows.append((Cell(lbl), Cell(point), Cell(label(str(r.get("response"))), ""), num_cell(r.get("n")),
                         num_cell(r.get("observed_mean")), num_cell(r.get("predicted")),
                         Cell(f"{number(r.get('pi_low'))} … {number(r.get('pi_high'))}", "num"),
                         Cell(p_value(r.get("p")), "num"),
                         Cell("yes" if confirmed else "no", "ok" if confirmed else "miss")))
    if rows:
        blocks.insert(0, Table("Confirmation runs against each fitted model", ("model", "point", "response", "n",
                                                                             "observed mean", "predicted",
                                                                             level or "prediction interval", "p",
                                                                             "confirmed"),
                               tuple(rows), key="confirmation",
                               notes=("The interval is for the mean of n new runs at the point "
                                      "(yhat ± t·sqrt(se_mean² + σ²/n)): inside it, the model holds there to within "
                                      "its own noise; outside, it does not. p: the two-sided test of the difference.",)))
        held = sum(r[-1].text == "yes" for r in rows)
        blocks.insert(1, Paragraph(f"{held} of {len(rows)} comparisons confirmed."))
    return Section("confirmation", "Confirmation runs (the laboratory's 60° test)" if study.paper
                   else "Confirmation runs", tuple(blocks))
