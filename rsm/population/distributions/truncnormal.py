"""``truncnormal``: a normal of ``mean`` and ``sd`` (the parent's, before truncation) cut to
[low, high]; the draws' own mean and sd follow (scipy.stats.truncnorm).

The inverse CDF is written out rather than taken from ``scipy.stats.truncnorm.ppf``, which
evaluates numpy's ``exp``/``log``/``log1p`` ufuncs and so draws differently in the last bit on
CPUs where numpy has its own AVX-512 kernels. Here only ``scipy.special.ndtr``/``ndtri`` (the C
library underneath) and exact arithmetic are used, and each draw is taken from whichever tail
of the parent normal keeps its probability small, so it is accurate far into either tail."""
import numpy as np
from scipy import special, stats

from ...errors import RsmInputError
from . import Distribution, number, positive

NAME = "truncnormal"
FIELDS = ("mean", "sd", "low", "high")


def mass_between(alpha: float, beta: float) -> float:
    """P(alpha < Z < beta) for a standard normal Z, without the cancellation of Φ(β) − Φ(α)
    near 1: from the tail both bounds lie in, or as 1 minus both tails."""
    if beta <= 0:
        return float(special.ndtr(beta) - special.ndtr(alpha))
    if alpha >= 0:
        return float(special.ndtr(-alpha) - special.ndtr(-beta))
    return float(1.0 - special.ndtr(alpha) - special.ndtr(-beta))


def standard_ppf(u: np.ndarray, alpha: float, beta: float) -> np.ndarray:
    """The u-quantiles of a standard normal truncated to [alpha, beta].

    Φ(z) = Φ(α) + u·m with m the mass between; where that is above ½ the upper tail
    1 − Φ(z) = Q(β) + (1 − u)·m is used instead, so ndtri never sees a probability near 1."""
    u = np.asarray(u, float)
    m = mass_between(alpha, beta)
    lower = special.ndtr(alpha) + u * m
    upper = special.ndtr(-beta) + (1.0 - u) * m
    z = np.where(lower <= 0.5, special.ndtri(np.minimum(lower, 0.5)), -special.ndtri(np.minimum(upper, 0.5)))
    return np.clip(z, alpha, beta)


def make(spec, where):
    mu, sd = number(spec, "mean", where), positive(spec, "sd", where)
    lo, hi = number(spec, "low", where), number(spec, "high", where)
    if not lo < hi:
        raise RsmInputError(f"{where}: low = {lo:g} must be below high = {hi:g}")
    alpha, beta = (lo - mu) / sd, (hi - mu) / sd
    if not mass_between(alpha, beta) > 1e-12:
        raise RsmInputError(f"{where}: [low, high] holds almost none of the normal's mass")
    truncated = stats.truncnorm(alpha, beta, loc=mu, scale=sd)   # only for the draws' mean and sd
    return Distribution(NAME, (("mean", mu), ("sd", sd), ("low", lo), ("high", hi)),
                        lambda u, drawn: np.clip(mu + sd * standard_ppf(u, alpha, beta), lo, hi),
                        float(truncated.mean()), float(truncated.std()))
