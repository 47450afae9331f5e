"""What a population's runs at one design point add up to.

``retention_rate`` is the share of *picked* apples (the layer separated or the stalk broke)
whose stalk stayed on the fruit, ``detached / (detached + stalk_broken)``: the paper's Table 11
reports the retention rate "for successful apples" in the same way. Its 95% interval is
Wilson's (statsmodels ``proportion_confint(method="wilson")``), which keeps inside [0, 1] and
covers close to 95% even at rates near 1, where the normal approximation does not. The shares
of each outcome are over all apples (``share_failed`` for runs that failed or timed out, which
are in no other count). Force and time statistics are over picked apples.
"""
from __future__ import annotations

import math

import numpy as np

OUTCOME_COLUMNS = ("detached", "stalk_broken", "no_separation")
QUANTILES = (0.05, 0.5, 0.95)
SUMMARY_COLUMNS = (
    "n_apples", "n_picked", "retention_rate", "retention_low95", "retention_high95",
    *(f"share_{o}" for o in OUTCOME_COLUMNS), "share_failed",
    *(f"{r}_{s}" for r in ("force_N", "time_s") for s in ("mean", "q05", "q50", "q95")),
)


def wilson_interval(count: int, n: int, alpha: float = 0.05) -> tuple[float, float]:
    from statsmodels.stats.proportion import proportion_confint

    if n == 0:
        return math.nan, math.nan
    lo, hi = proportion_confint(count, n, alpha=alpha, method="wilson")
    return float(lo), float(hi)


def summarise_point(rows: list[dict]) -> dict:
    """Summary of one design point from its apples' store rows (status, outcome, force_N, time_s)."""
    n = len(rows)
    outcomes = [r.get("outcome") or "" for r in rows]
    count = {o: sum(1 for x in outcomes if x == o) for o in OUTCOME_COLUMNS}
    failed = sum(1 for r in rows if r["status"] in ("failed", "timeout"))
    picked = count["detached"] + count["stalk_broken"]
    out = {"n_apples": n, "n_picked": picked}
    out["retention_rate"] = count["detached"] / picked if picked else math.nan
    out["retention_low95"], out["retention_high95"] = wilson_interval(count["detached"], picked)
    for o in OUTCOME_COLUMNS:
        out[f"share_{o}"] = count[o] / n if n else math.nan
    out["share_failed"] = failed / n if n else math.nan
    ok = [r for r in rows if r["status"] == "ok" and (r.get("outcome") or "") in ("detached", "stalk_broken")]
    for resp in ("force_N", "time_s"):
        values = np.array([r[resp] for r in ok], float)
        if values.size:
            out[f"{resp}_mean"] = float(values.mean())
            for q in QUANTILES:
                out[f"{resp}_q{int(round(100 * q)):02d}"] = float(np.quantile(values, q))
        else:
            out[f"{resp}_mean"] = math.nan
            for q in QUANTILES:
                out[f"{resp}_q{int(round(100 * q)):02d}"] = math.nan
    return out
