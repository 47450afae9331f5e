"""Box-Behnken designs (pydoe bbdesign): edge mid-points of the cube, three levels per factor."""
from .. import pydoe_backend

NAME = "box-behnken"
HELP = "Box-Behnken, three levels per factor (3 or more factors)"


def coded(n_factors, options):
    pydoe_backend.require_factors(n_factors, 3, "a Box-Behnken design")
    return pydoe_backend.box_behnken(n_factors, 0)
