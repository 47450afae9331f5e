"""Calibration of the solver against measurements (issue 13): data files, residuals, the loop.

- ``quantities``: the measured quantities a data file may name (unit, point or angle sweep).
- ``measurements``: the measurement file format and its loader (frozen dataclasses).
- ``effects``: a candidate effect as the loop sees it (parameters, bounds, off value).
- ``predict``: the batch predictor contract and the memoising evaluator of measurement rows.
- ``noise``: each row's standard error (its sd, or a relative noise given or from replicates).
- ``fitting``: bounded least squares of effects' parameters and leave-one-group-out errors.
- ``loop``: forward selection with a chi-square noise test and a held-out test (``calibrate``).
- ``result``: the result and its JSON; ``report``: its Markdown page and residual figures.
- ``solver_backend``: the solver as a batch predictor, every solve through ``rsm.runs``' store.
- ``synthetic``, ``analytic_double``: planted-effect data and a closed-form stand-in for the
  solver, for testing the statistics without solving.
"""
from .measurements import Condition, Measurement, MeasurementSet, load_measurements, parse_measurements  # noqa: F401
from .quantities import QUANTITIES  # noqa: F401
