"""``lognormal``: a positive variable with mean ``mean`` and standard deviation ``sd`` of the
variable itself (not of its log): log X ~ N(m, s) with s² = ln(1 + (sd/mean)²), m = ln(mean) - s²/2.
For a positive quantity reported as mean ± sd whose normal would reach zero."""
import math

from scipy import special

from . import Distribution, positive, with_libm

NAME = "lognormal"
FIELDS = ("mean", "sd")


def make(spec, where):
    mean, sd = positive(spec, "mean", where), positive(spec, "sd", where)
    try:
        s = math.sqrt(math.log1p((sd / mean) ** 2))
    except OverflowError:  # sd/mean above 1e154: ln(1 + r²) = 2 ln r to double precision
        s = math.sqrt(2 * math.log(sd / mean))
    scale = math.exp(math.log(mean) - 0.5 * s * s)
    # scipy.stats.lognorm.ppf's formula, scale * exp(s * ndtri(u)), with exp from the C library
    return Distribution(NAME, (("mean", mean), ("sd", sd)),
                        lambda u, drawn: scale * with_libm(math.exp, s * special.ndtri(u)), mean, sd)
