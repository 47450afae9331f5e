"""Box-Behnken designs (pydoe bbdesign): edge mid-points of the cube, three levels per factor."""
from .. import pydoe_backend

NAME = "box-behnken"
HELP = "Box-Behnken, three levels per factor (3 or more factors)"
MODEL = "quadratic"   # the model the design is made for: rsm design warns when it cannot estimate it


def default_center(n_factors, options):
    """pydoe's default number of centre runs (3 for 3 and 4 factors): without any, every run has
    the same sum of squared coded levels, so the squares cannot be told from the intercept."""
    pydoe_backend.require_factors(n_factors, 3, "a Box-Behnken design")
    return pydoe_backend.box_behnken_default_centre(n_factors)


def coded(n_factors, options):
    pydoe_backend.require_factors(n_factors, 3, "a Box-Behnken design")
    return pydoe_backend.box_behnken(n_factors, 0)
