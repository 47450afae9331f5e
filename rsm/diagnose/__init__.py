"""``rsm diagnose``: find the effect a response-surface model lacks, add it, and report the error
before and after.

    from rsm.diagnose import build_diagnosis_problem, run, SelectConfig
    problem = build_diagnosis_problem(df, factors, "force_N", order_column="run")
    result = run(problem, SelectConfig(seed=1))     # a DiagnoseResult: .diagnosis, .corrected
    result.diagnosis.to_frame("effects")            # every table as a DataFrame (tests, outliers, ...)

Detection (``detect``), attribution (``attribute``), cross-validated addition (``select``), the
candidate library (``candidates``, one module per kind), reports (``report``, ``plots``).
"""
from .core import Corrected, DiagnoseResult, DiagnosisProblem, build_diagnosis_problem, run  # noqa: F401
from .result import Diagnosis, EffectRecord, ErrorSummary, TestResult  # noqa: F401
from .select import SelectConfig  # noqa: F401
