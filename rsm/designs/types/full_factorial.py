"""General full factorial (pydoe fullfact): every combination of each factor's levels."""
from ...errors import RsmInputError
from .. import pydoe_backend

NAME = "full-factorial"
HELP = "every combination of --levels levels per factor (default 2)"


def add_arguments(group):
    group.add_argument("--levels", type=int, default=2, help="levels per factor for full-factorial (default 2)")


def coded(n_factors, options):
    if options.levels < 2:
        raise RsmInputError("--levels must be at least 2")
    return pydoe_backend.full_factorial([options.levels] * n_factors)
