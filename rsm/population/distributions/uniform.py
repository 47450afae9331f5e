"""``uniform``: uniform on [low, high]."""
import math

from ...errors import RsmInputError
from . import Distribution, number

NAME = "uniform"
FIELDS = ("low", "high")


def make(spec, where):
    lo, hi = number(spec, "low", where), number(spec, "high", where)
    if not lo < hi:
        raise RsmInputError(f"{where}: low = {lo:g} must be below high = {hi:g}")
    return Distribution(NAME, (("low", lo), ("high", hi)), lambda u, drawn: lo + (hi - lo) * u,
                        0.5 * (lo + hi), (hi - lo) / math.sqrt(12))
