"""``truncnormal``: a normal of ``mean`` and ``sd`` (the parent's, before truncation) cut to
[low, high]; the draws' own mean and sd follow (scipy.stats.truncnorm)."""
from scipy import stats

from ...errors import RsmInputError
from . import Distribution, number, positive

NAME = "truncnormal"
FIELDS = ("mean", "sd", "low", "high")


def make(spec, where):
    mu, sd = number(spec, "mean", where), positive(spec, "sd", where)
    lo, hi = number(spec, "low", where), number(spec, "high", where)
    if not lo < hi:
        raise RsmInputError(f"{where}: low = {lo:g} must be below high = {hi:g}")
    dist = stats.truncnorm((lo - mu) / sd, (hi - mu) / sd, loc=mu, scale=sd)
    if not dist.cdf(hi) - dist.cdf(lo) > 0 or not 1e-12 < stats.norm.cdf((hi - mu) / sd) - stats.norm.cdf((lo - mu) / sd):
        raise RsmInputError(f"{where}: [low, high] holds almost none of the normal's mass")
    return Distribution(NAME, (("mean", mu), ("sd", sd), ("low", lo), ("high", hi)),
                        lambda u, drawn: dist.ppf(u), float(dist.mean()), float(dist.std()))
