"""Latin hypercube samples (pydoe lhs), seeded by --seed."""
from ...errors import RsmInputError
from .. import pydoe_backend

NAME = "lhs"
CRITERIA = ("center", "maximin", "centermaximin", "correlation")
HELP = "Latin hypercube of --samples runs (seeded by --seed)"


def add_arguments(group):
    group.add_argument("--samples", type=int, help="number of LHS runs (default 10 per factor)")
    # --criterion is shared with --type optimal (D|I), so rsm design declares it once


def coded(n_factors, options):
    if options.criterion is not None and options.criterion not in CRITERIA:
        raise RsmInputError(f"--criterion {options.criterion} is for --type optimal; LHS takes {', '.join(CRITERIA)}")
    samples = options.samples if options.samples is not None else 10 * n_factors
    if samples < 2:
        raise RsmInputError("--samples must be at least 2")
    return pydoe_backend.latin_hypercube(n_factors, samples, options.criterion, options.seed or 0)
