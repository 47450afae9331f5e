"""``normal``: mean ``mean``, standard deviation ``sd`` (> 0)."""
from scipy import stats

from . import Distribution, number, positive

NAME = "normal"
FIELDS = ("mean", "sd")


def make(spec, where):
    mu, sd = number(spec, "mean", where), positive(spec, "sd", where)
    return Distribution(NAME, (("mean", mu), ("sd", sd)), lambda u, drawn: stats.norm.ppf(u, loc=mu, scale=sd), mu, sd)
