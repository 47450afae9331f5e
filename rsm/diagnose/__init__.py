"""``rsm diagnose``: find the effect a response-surface model lacks, add it, and report the error
before and after.

    from rsm.diagnose import build_diagnosis_problem, run, SelectConfig
    problem = build_diagnosis_problem(df, factors, "force_N", order_column="run")
    diagnosis, corrected = run(problem, SelectConfig(seed=1))

Detection (``detect``), attribution (``attribute``), cross-validated addition (``select``), the
candidate library (``candidates``, one module per kind), reports (``report``, ``plots``).
"""
from .core import Corrected, DiagnosisProblem, build_diagnosis_problem, run  # noqa: F401
from .result import Diagnosis, EffectRecord, ErrorSummary, TestResult  # noqa: F401
from .select import SelectConfig  # noqa: F401
