"""Two-level fractional factorial (pydoe fracfact / fracfact_by_res)."""
from ...errors import RsmInputError
from .. import pydoe_backend

NAME = "fractional-factorial"
HELP = "two-level fractional factorial from --generator (e.g. 'a b ab') or --resolution"


def add_arguments(group):
    group.add_argument("--generator", help="fractional-factorial generator, one word per factor, e.g. 'a b c abc'")
    group.add_argument("--resolution", type=int, help="fractional-factorial resolution (used without --generator)")


def coded(n_factors, options):
    if options.generator:
        words = options.generator.split()
        if len(words) != n_factors:
            raise RsmInputError(f"--generator has {len(words)} words for {n_factors} factors")
        if any(not w.isalpha() for w in words):
            raise RsmInputError(f"--generator {options.generator!r} must be letters and spaces, e.g. 'a b ab'")
        try:
            return pydoe_backend.fractional_factorial(options.generator)
        except ValueError as exc:  # pydoe's own check of the words (letters, confounding, repeats)
            raise RsmInputError(f"--generator {options.generator!r} is not valid: {exc}") from None
    if options.resolution is None:
        raise RsmInputError("fractional-factorial needs --generator or --resolution")
    try:
        return pydoe_backend.fractional_factorial_by_resolution(n_factors, options.resolution)
    except ValueError as exc:
        raise RsmInputError(f"no fractional factorial of resolution {options.resolution} for {n_factors} factors: {exc}") from None
