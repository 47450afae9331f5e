"""``scaled``: ``factor`` times another drawn parameter ``of`` (e.g. the joint's offset as half
the branch's diameter), so geometry that the model ties together stays consistent."""
import numpy as np

from ...errors import RsmInputError
from . import Distribution, number

NAME = "scaled"
FIELDS = ("of", "factor")


def make(spec, where):
    of, factor = spec.get("of"), number(spec, "factor", where)
    if not isinstance(of, str) or not of:
        raise RsmInputError(f"{where}: of must name another parameter of the population")
    return Distribution(NAME, (("of", of), ("factor", factor)),
                        lambda u, drawn: factor * np.asarray(drawn[of]), needs=(of,))
