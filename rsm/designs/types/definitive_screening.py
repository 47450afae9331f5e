"""Definitive screening designs (Jones & Nachtsheim 2011; pydoe definitive_screening_design):
three levels per factor, main effects orthogonal to each other and to every two-factor interaction
and square, in about 2k + 1 runs."""
from .. import pydoe_backend

NAME = "dsd"
HELP = "definitive screening, three levels, about 2k+1 runs (3 or more factors)"


def coded(n_factors, options):
    pydoe_backend.require_factors(n_factors, 3, "a definitive screening design")
    return pydoe_backend.definitive_screening(n_factors)
