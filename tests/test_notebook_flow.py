"""The whole flow from a notebook, with Python objects only (issue 16, acceptance 5): a design from
``make_design(kind, factors, **options)``, its runs through ``rsm.runs`` with the solver's test
double, the fits, the desirability optimum and the diagnosis — every table a DataFrame, figures
returned as Figures, and the notebook's matplotlib backend left as it chose."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

TESTS = Path(__file__).resolve().parent

NOTEBOOK = r'''
import json, sys
from pathlib import Path
import matplotlib
matplotlib.use("svg")                      # the notebook's own choice
import pandas as pd
from matplotlib.figure import Figure

from rsm.designs import make_design
from rsm.factors import Factor
from rsm.runs import CampaignConfig, RunStore, run_campaign
from rsm.runs.design import read_design
from rsm.runs.executors import SerialExecutor
from rsm.runs.solvers import build_params, resolve_solver, solver_io
from rsm.fit import FitResult, fit_models
from rsm.optimise import GoalSpec, build_optimisation_problem, optimise
from rsm.optimise.plot import desirability_figure
from rsm.diagnose import SelectConfig, build_diagnosis_problem, run
from rsm.diagnose.plots import residual_figure

out = Path(sys.argv[1])
factors = [Factor("angle_deg", 0, 90), Factor("pull_mm_s", 2, 10), Factor("twist_rad_s", 0, 3.14)]
design = make_design("box-behnken", factors, center=3, seed=1)

spec = "doubles.fake_solver:simulate"
ref = resolve_solver(spec)
overrides, params = build_params(ref, [])
store = RunStore(out / "runs.sqlite")
summary = run_campaign(read_design(design.write(out / "design.csv"), solver_io(spec)),
                       CampaignConfig(ref, params, overrides, fidelity="coarse"), store, SerialExecutor())
store.close()
runs = design.table.assign(force_N=[r["force_N"] for r in summary.rows], time_s=[r["time_s"] for r in summary.rows])

fit = fit_models(runs, list(design.factors), ["force_N", "time_s"])
tables = {f"fit {r} {t}": fit.responses[r].to_frame(t) for r in fit.responses
          for t in ("anova", "fit", "coefficients_coded", "coefficients_actual", "diagnostics", "canonical")}
tables["fit statistics"] = fit.to_frame()
assert FitResult.from_dict(fit.to_dict()).to_dict() == fit.to_dict()

problem = build_optimisation_problem(fit.models, [GoalSpec("force_N", "minimize", 5, 40),
                                                  GoalSpec("time_s", "minimize", 0.1, 5)])
best = optimise(problem)
tables["optimum solutions"] = best.to_frame()

prob = build_diagnosis_problem(runs, list(design.factors), "force_N", exclude=["time_s"])
result = run(prob, SelectConfig(seed=1, cv_repeats=2))
diagnosis, corrected = result                      # a named result that still unpacks
tables.update({f"diagnosis {t}": result.diagnosis.to_frame(t) for t in ("tests", "outliers", "effects",
                                                                         "candidates", "errors")})
figures = [desirability_figure(best, ("angle_deg", "pull_mm_s")),
           residual_figure(prob, diagnosis, runs[[f.name for f in factors]].to_numpy(float))]

print(json.dumps({
    "runs": len(runs), "statuses": summary.statuses,
    "tables": {k: [type(v).__name__, len(v), len(v.columns)] for k, v in tables.items()},
    "anova_sources": list(tables["fit force_N anova"]["source"]),
    "best_D": float(best.best.overall), "best_in_frame": float(tables["optimum solutions"].loc[0, "D"]),
    "figures": [isinstance(f, Figure) for f in figures],
    "backend": matplotlib.get_backend(), "pyplot_loaded": "matplotlib.pyplot" in sys.modules,
    "diagnosis_is_named": type(result).__name__, "corrected_is": type(corrected).__name__,
}))
'''


def test_design_run_fit_optimise_diagnose_from_python_objects(tmp_path):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(TESTS.parent), str(TESTS), os.environ.get("PYTHONPATH", "")]
                                                      ).rstrip(os.pathsep))
    done = subprocess.run([sys.executable, "-c", NOTEBOOK, str(tmp_path)], capture_output=True, text=True, env=env,
                          timeout=300, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    got = json.loads(done.stdout.strip().splitlines()[-1])
    # Box-Behnken on 3 factors with 3 centre runs: 15 rows, 13 distinct runs (the centre runs share one)
    assert got["runs"] == 15 and got["statuses"] == {"ok": 13}
    assert len(got["tables"]) == 19
    assert all(kind == "DataFrame" and n_cols > 0 for kind, _, n_cols in got["tables"].values())
    may_be_empty = {"diagnosis outliers", "diagnosis effects"}      # what the double's data happen to show
    assert all(n_rows > 0 for k, (_, n_rows, _) in got["tables"].items() if k not in may_be_empty)
    assert got["tables"]["fit force_N diagnostics"][1] == 15
    assert got["anova_sources"][0] == "Model" and "Cor Total" in got["anova_sources"]
    assert got["best_D"] == got["best_in_frame"] > 0
    assert got["figures"] == [True, True]
    assert got["backend"] == "svg" and got["pyplot_loaded"] is False, "the notebook's backend is left as it chose"
    assert (got["diagnosis_is_named"], got["corrected_is"]) == ("DiagnoseResult", "Corrected")


def test_fit_models_and_the_diagnosis_take_column_names_coded_over_the_datas_range():
    import numpy as np
    import pandas as pd
    import pytest

    from rsm.diagnose import build_diagnosis_problem
    from rsm.factors import Factor
    from rsm.fit import fit_models
    from rsm.reference import reference_dir

    data = pd.read_csv(reference_dir("chemreact") / "chemreact.csv")
    by_name = fit_models(data, ["Time", "Temp"], ["Yield"])
    spans = [Factor(c, float(data[c].min()), float(data[c].max())) for c in ("Time", "Temp")]
    assert by_name.factors == tuple(spans)
    assert np.array_equal(by_name.models["Yield"].coef_coded, fit_models(data, spans, ["Yield"]).models["Yield"].coef_coded)
    named = build_diagnosis_problem(data, ["Time", "Temp"], "Yield", exclude=["Block"])
    assert named.factor_names == ("Time", "Temp")
    assert np.array_equal(named.x_coded, build_diagnosis_problem(data, spans, "Yield", exclude=["Block"]).x_coded)
    assert named.x_coded.min() == -1 and named.x_coded.max() == 1
    with pytest.raises(TypeError, match=r"a factor is an rsm.factors.Factor \(name, low, high\) or a column name, not 3"):
        fit_models(data, ["Time", 3], ["Yield"])
    from rsm.errors import RsmInputError
    with pytest.raises(RsmInputError, match=r"factor 'Tmie' is not in the data \(did you mean 'Time'\?\)"):
        fit_models(data, ["Tmie", "Temp"], ["Yield"])
