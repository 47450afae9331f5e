"""``fixed``: every apple has ``value``."""
import numpy as np

from . import Distribution, number

NAME = "fixed"
FIELDS = ("value",)


def make(spec, where):
    value = number(spec, "value", where)
    return Distribution(NAME, (("value", value),), lambda u, drawn: np.full(np.shape(u), value), value, 0.0)
