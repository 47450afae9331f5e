"""``histogram``: piecewise uniform over bins, ``edges`` (increasing) with ``weights`` (one per
bin, > 0, normalised; leave an empty bin out): a measured histogram taken as it is reported, with no assumed shape."""
import numpy as np

from ...errors import RsmInputError
from . import Distribution

NAME = "histogram"
FIELDS = ("edges", "weights")


def _numbers(spec, key, where):
    value = spec.get(key)
    if not isinstance(value, list) or not value or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) for v in value):
        raise RsmInputError(f"{where}: {key} must be a list of finite numbers")
    return np.array(value, float)


def make(spec, where):
    edges, weights = _numbers(spec, "edges", where), _numbers(spec, "weights", where)
    if edges.size != weights.size + 1:
        raise RsmInputError(f"{where}: {edges.size} edges need {edges.size - 1} weights, not {weights.size}")
    if np.any(np.diff(edges) <= 0):
        raise RsmInputError(f"{where}: edges must increase")
    if np.any(weights <= 0):
        raise RsmInputError(f"{where}: weights must be positive")
    p = weights / weights.sum()
    cdf = np.concatenate([[0.0], np.cumsum(p)])
    cdf[-1] = 1.0
    mids, widths = 0.5 * (edges[1:] + edges[:-1]), np.diff(edges)
    mean = float(p @ mids)
    var = float(p @ (widths ** 2 / 12 + mids ** 2)) - mean ** 2
    return Distribution(NAME, (("edges", tuple(edges)), ("weights", tuple(weights))),
                        lambda u, drawn: np.interp(u, cdf, edges), mean, float(np.sqrt(max(var, 0.0))))
