"""Definitive screening designs (Jones & Nachtsheim 2011; pydoe definitive_screening_design):
three levels per factor, main effects orthogonal to each other and to every two-factor interaction
and square, in about 2k + 1 runs."""
from ...errors import RsmInputError
from .. import pydoe_backend

NAME = "dsd"
HELP = "definitive screening, three levels, about 2k+1 runs (3 or more factors)"


def add_arguments(group):
    pass


def coded(n_factors, args):
    if n_factors < 3:
        raise RsmInputError("a definitive screening design needs at least 3 factors")
    return pydoe_backend.definitive_screening(n_factors)
