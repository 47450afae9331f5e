"""Proportions from population runs fitted on the logit scale.

A population summary (``rsm run --population``) gives per design point ``retention_rate`` =
k / n with n = ``n_picked``. ``rsm fit`` fits its empirical logit z = ln((k + 1/2) / (n - k + 1/2))
(Haldane's / Cox's continuity correction) with the same least squares, Type III ANOVA,
diagnostics and canonical analysis as any response, and the stored model predicts on the rate
scale, 1 / (1 + exp(-z)), so ``rsm optimise`` sets goals on the rate itself.

Why not a binomial GLM (statsmodels ``GLM(family=Binomial())``): its maximum-likelihood
coefficients do not exist when points sit at 0% or 100% retention (separation), which is this
model's common case, while the empirical logit stays finite there; and the logit-scale linear
model keeps the ANOVA, lack-of-fit test and desirability optimiser of every other response. The
price: equal weights, although the logit's variance 1/(n p (1-p)) grows toward 0% and 100%.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.special import expit

LOGIT_RESPONSES = ("retention_rate",)   # responses that are shares of the trials column
TRIALS_COLUMN = "n_picked"


# Both directions go through the C library's log and exp (math.log, scipy's expit), not numpy's
# float64 log/tanh: numpy evaluates those with its own SIMD kernels where the CPU has them, which
# differ from the C library in the last bit (numpy issue #23523), and a fit's optimum then moves in
# its 9th digit from one machine to the next.

def empirical_logit(rate, n) -> np.ndarray:
    """ln((k + 1/2) / (n - k + 1/2)) with k = rate * n."""
    rate, n = np.asarray(rate, float), np.asarray(n, float)
    k = rate * n
    ratio = (k + 0.5) / (n - k + 0.5)
    return np.array([math.log(v) for v in ratio.ravel()], dtype=float).reshape(ratio.shape)


def inverse_logit(z) -> np.ndarray:
    """1 / (1 + exp(-z)), without overflow."""
    return expit(np.asarray(z, float))
