"""Seeded check of ``rsm augment``: data sets from ``simulate`` on a design where the planted term is
aliased (a CCD, where x1^2 x2, x2 x3^2 and x2^3 coincide after the quadratic), diagnosed; the
ambiguous group's discriminating runs added (or, as the baseline, the same number of runs drawn
uniformly in the factor box), responses simulated there from the same truth with fresh noise, and
the augmented data diagnosed again.

The new runs' responses follow ``simulate.make_dataset``: the quadratic truth, the planted column
(centred by its mean over the original runs and scaled as there, so the effect has the size the
original data carry) and noise of sd ``SIGMA``; the extra columns get fresh draws (``aux`` normal,
``batch`` a random level) and the run order continues after the original runs.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..terms import model_matrix, model_terms
from .simulate import SIGMA, Scenario, _rms, draw_truth, expected_key, lacking_part, make_dataset, planted_column

ARMS = ("t_optimal", "random")


@dataclass(frozen=True)
class AugmentOutcome:
    ambiguous_before: bool        # the first diagnosis stopped on a group holding the planted term
    first_after: str              # key of the first effect added on the augmented data ("" if none)
    hit: bool                     # first_after is the planted term
    min_noncentrality: float      # T arm: the criterion reached (NaN for the random arm)


def _planted_scale(sc: Scenario, e_old: np.ndarray) -> tuple[float, float]:
    """(scale, centre) with which make_dataset planted the column: mu += (e - centre) * scale."""
    centre = float(e_old.mean())
    rms = _rms(lacking_part(sc.x_coded, e_old - centre))
    return sc.snr * SIGMA / rms, centre


def augment_trial(sc: Scenario, seed: int, arm: str, n_new: int = 4, starts: int = 3, cfg=None) -> AugmentOutcome:
    """One data set: diagnose, augment by ``arm`` (``t_optimal``: rsm augment's runs for the ambiguous
    group, if the diagnosis has one holding the planted term, else no augmentation; ``random``: uniform
    runs in the box whatever the diagnosis), simulate the new responses, diagnose again."""
    from .core import build_diagnosis_problem, run
    from .next_runs import ambiguity_problem, choose_runs
    from .report import json_document
    from .select import SelectConfig

    if arm not in ARMS:
        raise ValueError(f"arm must be one of {', '.join(ARMS)}")
    cfg = cfg or SelectConfig()
    factors = list(sc.factors)
    names = [f.name for f in factors]
    key = expected_key(sc, names)
    rng = np.random.default_rng(seed)  # the same stream as simulate.trial, so the data sets are the same
    truth = draw_truth(sc, rng)
    df = make_dataset(sc, truth, rng)
    diag, _ = run(build_diagnosis_problem(df, factors, "y", order_column="run"), cfg, with_tests=False)
    group = [e.key for e in diag.ambiguous[0]] if diag.ambiguous else []
    ambiguous = key in group
    lam = float("nan")
    new_rng = np.random.default_rng([seed, ARMS.index(arm) + 1])
    if arm == "t_optimal":
        if not ambiguous:
            return AugmentOutcome(False, diag.effects[0].key if diag.effects else "", False, lam)
        inputs = {"data_path": "(in memory)", "factors": [f.to_dict() for f in factors], "base": "quadratic",
                  "order_column": "run", "exclude": [], "responses": ["y"]}
        doc = json_document([diag], ["simulate_augment"], "", inputs=inputs)
        problem = ambiguity_problem(doc, df, "(in memory)")
        result = choose_runs(problem, n_new, starts=starts, seed=seed)
        new_coded, lam = result.new_coded, result.criterion_after
    else:
        new_coded = new_rng.uniform(-1.0, 1.0, (n_new, len(factors)))
    # responses at the new runs from the same truth
    e_old = planted_column(sc, {"aux": df["aux"].to_numpy(), "batch": df["batch"].to_numpy(),
                                "run": df["run"].to_numpy()})
    scale, centre = _planted_scale(sc, e_old)
    sc_new = Scenario(new_coded, sc.factors, sc.kind, sc.snr, sc.a2b_term, sc.cube_term, sc.snr_basis)
    e_new = planted_column(sc_new, {})
    X0 = model_matrix(new_coded, model_terms(len(factors), "quadratic"))
    y_new = X0 @ truth.beta + (e_new - centre) * scale + SIGMA * new_rng.standard_normal(n_new)
    new = pd.DataFrame(np.column_stack([f.decode(new_coded[:, j]) for j, f in enumerate(factors)]), columns=names)
    new["aux"] = new_rng.standard_normal(n_new)
    new["batch"] = new_rng.choice(np.array(["b1", "b2"]), n_new)
    new["run"] = np.arange(len(df) + 1, len(df) + n_new + 1)
    new["y"] = y_new
    augmented = pd.concat([df, new], ignore_index=True)
    after, _ = run(build_diagnosis_problem(augmented, factors, "y", order_column="run"), cfg, with_tests=False)
    first = after.effects[0].key if after.effects else ""
    return AugmentOutcome(ambiguous, first, first == key, lam)
