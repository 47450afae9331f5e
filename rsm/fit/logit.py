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

import numpy as np

LOGIT_RESPONSES = ("retention_rate",)   # responses that are shares of the trials column
TRIALS_COLUMN = "n_picked"


def empirical_logit(rate, n) -> np.ndarray:
    rate, n = np.asarray(rate, float), np.asarray(n, float)
    k = rate * n
    return np.log((k + 0.5) / (n - k + 0.5))


def inverse_logit(z) -> np.ndarray:
    z = np.asarray(z, float)
    return 0.5 * (1.0 + np.tanh(0.5 * z))   # = 1/(1+exp(-z)), without overflow
