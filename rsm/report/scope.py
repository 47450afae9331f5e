"""Whether the report sets the study beside the paper.

The paper's tables (Table 6's runs, Tables 7-8's ANOVA, Eqs. 12-13, Table 10's optimum) describe
an experiment over angle, pull speed and twist speed. A study over the same factors is compared
with them, even on another design. A study over other factors (a design over stalk length and
angle, say) is another experiment: setting its ANOVA beside Table 7 compares rows that do not
correspond, so the report shows the study on its own (``rsm report --paper none``, the default
``auto`` choosing it for such a study).
"""
from __future__ import annotations

from .bao2024 import FACTORS
from .load import Missing, Study

CHOICES = ("auto", "bao2024", "none")

# pieces that exist only to compare with the paper (its Table 6 refitted, and that fit's optimum)
PAPER_PIECES = ("paper_fit", "paper_optimise")
# pieces an own study is not asked for: the paper's pieces, and the solver's validation against
# the paper's measurements (shown when the folder has one)
NOT_ASKED_OF_OWN_STUDY = PAPER_PIECES + ("validation",)


def study_factor_names(study: Study) -> tuple[str, ...] | None:
    """The study's factors: those of its fit, else of its results' or design's ranges sidecar;
    None when nothing in the folder names them."""
    if study.fit is not None and study.fit.result is not None:
        return tuple(f.name for f in study.fit.result.factors)
    for piece in (study.results, study.design):
        if piece is not None and piece.factors:
            return tuple(f.name for f in piece.factors)
    return None


def compares_paper(study: Study, choice: str = "auto") -> bool:
    """True when the report sets ``study`` beside the paper: ``choice`` "bao2024" always, "none"
    never, "auto" when the study's factors are the paper's (or nothing names them: an empty folder
    is reported as the paper's study, with the commands that make it)."""
    if choice not in CHOICES:
        raise ValueError(f"paper must be one of {', '.join(CHOICES)}, not {choice!r}")
    if choice != "auto":
        return choice == "bao2024"
    names = study_factor_names(study)
    return names is None or set(names) == set(FACTORS)


def own_missing(study: Study) -> tuple[Missing, ...]:
    """What an own study lacks: its missing pieces but the paper's, with the commands naming the
    study's own design and results files instead of the paper's."""
    out = []
    for m in study.missing:
        if m.piece in NOT_ASKED_OF_OWN_STUDY:
            continue
        out.append(Missing(m.piece, m.path, m.reason, own_hint(study, m.hint)))
    return tuple(out)


def own_hint(study: Study, hint: str) -> str:
    """A command of the paper's layout with the study's design and results files in it."""
    for piece, default in (("design", "designs/bao2024.csv"), ("results", "results/bao2024.csv")):
        got = getattr(study, piece)
        if got is not None:
            hint = hint.replace(default, study.rel(got.path))
    hint = hint.replace("rsm design --preset bao2024", "rsm design --type ...")
    return hint
