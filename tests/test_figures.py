"""Plotting goes through matplotlib's object API: every plotting function returns a Figure, and
none chooses or switches the backend or loads pyplot (a notebook's backend stays as it was)."""
import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SCRIPT = r'''
import sys, matplotlib
matplotlib.use("svg")   # the caller's choice, as a notebook's inline backend would be
import numpy as np
from matplotlib.figure import Figure
from rsm.reference import read_table
from rsm.fit import fit_models
from rsm.optimise import GoalSpec, build_optimisation_problem, optimise
from rsm.optimise.plot import desirability_figure
from rsm.diagnose import SelectConfig, build_diagnosis_problem, run
from rsm.diagnose.plots import residual_figure
from rsm.validation.solver import force_angle_figures
from rsm.cli.commands.solve import plot_history

from rsm.designs import preset_design
runs = read_table("table6_runs.csv")
coded = list(preset_design("bao2024").factors)
factors = [f.name for f in coded]
fit = fit_models(runs, coded, ["force_N"])
problem = build_optimisation_problem(fit.models, [GoalSpec("force_N", "minimize", 5, 15)])
figures = [desirability_figure(optimise(problem), ("angle_deg", "pull_mm_s"))]
prob = build_diagnosis_problem(runs, coded, "force_N", exclude=["time_s"])
diag, _ = run(prob, SelectConfig(cv_repeats=1))
figures.append(residual_figure(prob, diag, runs[factors].to_numpy(float)))
curve = {"ours": [{"angle_deg": 0.0, "force_N": 20.0}, {"angle_deg": 90.0, "force_N": 10.0}],
         "paper_table6": [{"angle_deg": 0.0, "force_N": 25.0, "pull_mm_s": 10.0, "twist_rad_s": 0.0}]}
report = {"force_angle": {"pull_only": {**curve, "pull_mm_s": 10.0}, "twist_only": {**curve, "twist_rad_s": 3.14}}}
figures += list(force_angle_figures(report).values())
class History:
    t_s, force_history_N, torque_history_Nmm = (0.0, 1.0), (0.0, 5.0), (0.0, 2.0)
figures.append(plot_history(History(), "a run"))
assert all(isinstance(f, Figure) for f in figures), figures
print(len(figures), matplotlib.get_backend(), "matplotlib.pyplot" in sys.modules)
'''


def test_plotting_functions_return_figures_and_leave_the_backend_and_pyplot_alone():
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["5", "svg", "False"]


def test_no_module_sets_a_matplotlib_backend_or_imports_pyplot():
    offenders = []
    for path in sorted((ROOT / "rsm").rglob("*.py")) + sorted((ROOT / "solver").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                names = [a.name for a in node.names] + ([node.module] if isinstance(node, ast.ImportFrom) else [])
                if any(n and ("pyplot" in n) for n in names):
                    offenders.append((path.name, "pyplot"))
            elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and \
                    node.func.attr in ("use", "switch_backend") and \
                    getattr(node.func.value, "id", "") in ("matplotlib", "plt", "mpl"):
                offenders.append((path.name, node.func.attr))
    assert offenders == []
