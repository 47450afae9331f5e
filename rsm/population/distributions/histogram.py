"""``histogram``: piecewise uniform over bins, ``edges`` (increasing) with ``weights`` (one per
bin, > 0, normalised; leave an empty bin out): a measured histogram taken as it is reported, with no assumed shape."""
import math

import numpy as np

from ...errors import RsmInputError
from ...format import is_finite_number
from . import Distribution

NAME = "histogram"
FIELDS = ("edges", "weights")


def _numbers(spec, key, where):
    value = spec.get(key)
    if not isinstance(value, list) or not value or not all(map(is_finite_number, value)):
        raise RsmInputError(f"{where}: {key} must be a list of finite numbers")
    return np.array(value, float)


def make(spec, where):
    edges, weights = _numbers(spec, "edges", where), _numbers(spec, "weights", where)
    if edges.size != weights.size + 1:
        raise RsmInputError(f"{where}: {edges.size} edges need {edges.size - 1} weights, not {weights.size}")
    if np.any(edges[1:] <= edges[:-1]):
        raise RsmInputError(f"{where}: edges must increase")
    if not math.isfinite(float(edges[-1]) - float(edges[0])):   # else the bin widths and mids overflow to inf
        raise RsmInputError(f"{where}: edges span {edges[0]:g} to {edges[-1]:g}, wider than a float holds")
    if np.any(weights <= 0):
        raise RsmInputError(f"{where}: weights must be positive")
    # by the largest first: weights of 1e308 sum to inf (and every draw fell in one bin)
    scaled = weights / weights.max()
    p = scaled / scaled.sum()
    cdf = np.concatenate([[0.0], np.cumsum(p)])
    cdf[-1] = 1.0
    widths = np.diff(edges)
    mids = edges[:-1] + widths / 2               # not (a + b) / 2: a + b overflows near 1e308
    mean = float(p @ mids)
    span = float(edges[-1] - edges[0])           # in units of the span: squares of 1e200 overflow
    var = float(p @ ((widths / span) ** 2 / 12 + ((mids - mean) / span) ** 2))
    return Distribution(NAME, (("edges", tuple(edges)), ("weights", tuple(weights))),
                        lambda u, drawn: np.interp(u, cdf, edges), mean, span * math.sqrt(var))
