"""The bao2024 profile: what the report knows about Bao et al. (2024) and this study's layout.

Everything paper-specific that the report's sections use lives here — the study's file layout
(default paths and the command that makes each file), the names the paper gives its factors,
responses, tables, equations and figures, and the names the report gives its two fits. The
paper's printed *numbers* are not here: they are read from ``rsm/data/bao2024/`` (via
:mod:`rsm.reference`). A study of another paper would get a profile module of its own.
"""
from __future__ import annotations

import pandas as pd

from .. import reference

TITLE = "Apple fruit-stalk abscission: response-surface study report"

FACTORS = ("angle_deg", "pull_mm_s", "twist_rad_s")
RESPONSES = ("force_N", "time_s")

FACTOR_LABELS = {"angle_deg": "angle (°)", "pull_mm_s": "pull (mm/s)", "twist_rad_s": "twist (rad/s)"}
RESPONSE_LABELS = {"force_N": "abscission force (N)", "time_s": "fracture time (s)"}

# response -> (reference file of its printed ANOVA, the paper's name of that table)
PAPER_ANOVA = {"force_N": ("table7_anova_force", "Table 7"), "time_s": ("table8_anova_time", "Table 8")}
# response -> the paper's name of its fitted equation in actual units
PAPER_EQUATIONS = {"force_N": "Eq. (12)", "time_s": "Eq. (13)"}

# (response, x factor, y factor) -> the paper's figure of that surface, the third factor at its centre
PAPER_FIGURES = {("force_N", "angle_deg", "pull_mm_s"): "Fig. 29", ("force_N", "angle_deg", "twist_rad_s"): "Fig. 30",
                 ("time_s", "angle_deg", "twist_rad_s"): "Fig. 31", ("time_s", "angle_deg", "pull_mm_s"): "Fig. 32"}
# ... and with the third factor at the optimum
PAPER_FIGURES_AT_OPTIMUM = {("force_N", "angle_deg", "pull_mm_s"): "Fig. 33",
                            ("time_s", "angle_deg", "twist_rad_s"): "Fig. 34"}

# The two fits the report compares with the paper: the refit of the paper's own Table 6 (tests the
# statistics) and the fit of our solver's runs (tests the solver). Study piece -> its label.
PAPER_FIT_LABEL = "refit of Table 6"
OUR_FIT_LABEL = "our runs"

# piece name -> (default path, fallback glob in the same folder, command that writes it)
LAYOUT = {
    "design": ("designs/bao2024.csv", "designs/*.csv", "rsm design --preset bao2024 -o designs/bao2024.csv"),
    "results": ("results/bao2024.csv", "results/*.csv", "rsm run designs/bao2024.csv -o results/bao2024.csv"),
    "validation": ("reports/solver_validation.json", None, "rsm validate -o reports/solver_validation.json"),
    "run": ("reports/run.json", None, "rsm run ... --json reports/run.json"),
    "fit": ("reports/fit.json", None, "rsm fit results/bao2024.csv ... --json reports/fit.json"),
    "paper_fit": ("reports/paper_fit.json", None,
                  "rsm fit rsm/data/bao2024/bao2024_table6_runs.csv ... --json reports/paper_fit.json"),
    "optimise": ("reports/optimise.json", None, "rsm optimise reports/fit.json ... --json reports/optimise.json"),
    "paper_optimise": ("reports/paper_optimise.json", None,
                       "rsm optimise reports/paper_fit.json ... --json reports/paper_optimise.json"),
    "diagnose": ("reports/diagnose.json", None, "rsm diagnose ... --json reports/diagnose.json"),
}


def label(name: str) -> str:
    """The report's name of a factor or response, with its unit ('angle (°)'); else the name."""
    return FACTOR_LABELS.get(name) or RESPONSE_LABELS.get(name) or name


def paper_table(name: str) -> pd.DataFrame | None:
    """One of the paper's tables from rsm/data/bao2024/ (e.g. "table6_runs.csv"), None if absent."""
    try:
        return reference.read_table(name)
    except (FileNotFoundError, OSError):
        return None
