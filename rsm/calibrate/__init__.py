"""Calibration of the solver against measurements (issue 13): data files, residuals, the loop.

- ``quantities``: the measured quantities a data file may name (unit, point or angle sweep).
- ``measurements``: the measurement file format and its loader (frozen dataclasses).
"""
from .measurements import Condition, Measurement, MeasurementSet, load_measurements, parse_measurements  # noqa: F401
from .quantities import QUANTITIES  # noqa: F401
