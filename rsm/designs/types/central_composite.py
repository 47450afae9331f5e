"""Central composite designs (pydoe ccdesign): 2^k factorial points at +-1, 2k axial points
and centre points. Circumscribed puts the axial points at +-alpha (outside the factor range),
inscribed scales the design so the axial points sit at +-1, face-centred uses alpha = 1.

``--blocks 2`` (pydoe block_ccdesign) puts the factorial points in one block and the axial points
in another, each with ``--center`` centre points, at the alpha that makes the blocks orthogonal
to every term of the quadratic model. ``--blocks 3`` (3 or more factors) also splits the factorial
block into two half fractions by the sign of the k-factor interaction (a term the quadratic does
not contain), each with ``--center`` centre points; the axial block keeps ``--center``.
"""
import numpy as np

from ...errors import RsmInputError
from .. import pydoe_backend
from ..generated import Generated

NAME = "ccd"
HELP = ("central composite; --face circumscribed|inscribed|faced, --alpha rotatable|orthogonal; "
        "--blocks 2|3 for orthogonal blocking (circumscribed, alpha set by the blocking)")
MODEL = "quadratic"   # the model the design is made for: rsm design warns when it cannot estimate it
FACES = {"circumscribed": "ccc", "inscribed": "cci", "faced": "ccf", "ccc": "ccc", "cci": "cci", "ccf": "ccf"}


def add_arguments(group):
    group.add_argument("--face", default="circumscribed", choices=sorted(FACES),
                       help="CCD variant (default circumscribed)")
    group.add_argument("--alpha", default="rotatable", choices=["rotatable", "orthogonal"],
                       help="CCD axial distance rule (default rotatable; with --blocks the blocking sets it)")
    group.add_argument("--blocks", type=int, metavar="N",
                       help="orthogonal blocks: 2 (factorial | axial) or 3 (two factorial halves | axial); "
                            "--center then gives the centre points of each block; a 'block' column is written")


def default_center(n_factors, options):
    """pydoe's default centre runs: in all 8 (ccdesign's 4 + 4) for an unblocked CCD, 4 per block
    for a blocked one (block_ccdesign's). A rotatable CCD of 2 factors without any has every run on
    one circle and cannot estimate the quadratic; with 3 or more it is nearly as ill-conditioned."""
    if n_factors < 2:
        raise RsmInputError("a central composite design needs at least 2 factors")
    if options.blocks is None or options.blocks == 1:
        return pydoe_backend.central_composite_default_centre(n_factors, options.alpha, FACES[options.face])
    return pydoe_backend.blocked_central_composite_default_centre(n_factors)


def generate(factors, options):
    n_factors = len(factors)
    if n_factors < 2:
        raise RsmInputError("a central composite design needs at least 2 factors")
    if options.blocks is None or options.blocks == 1:
        # centre points are added by rsm.designs, so none come from pydoe here
        return pydoe_backend.central_composite(n_factors, 0, 0, options.alpha, FACES[options.face])
    if FACES[options.face] != "ccc":
        raise RsmInputError("--blocks needs the circumscribed CCD (--face circumscribed): "
                            "orthogonal blocking sets the axial distance")
    c = int(options.center)
    if options.blocks == 2:
        coded, blocks = pydoe_backend.blocked_central_composite(n_factors, c, c)
    elif options.blocks == 3:
        if n_factors < 3:
            raise RsmInputError("--blocks 3 needs at least 3 factors (with 2 the split confounds A:B, a model term)")
        coded, blocks = pydoe_backend.blocked_central_composite(n_factors, 2 * c, c)
        fact = np.flatnonzero(blocks == 0)
        points = fact[np.any(coded[fact] != 0, axis=1)]
        centres = fact[np.all(coded[fact] == 0, axis=1)]
        half = np.prod(coded[points], axis=1) > 0
        first = np.concatenate([points[~half], centres[:c]])
        second = np.concatenate([points[half], centres[c:]])
        order = np.concatenate([first, second, np.flatnonzero(blocks == 1)])
        blocks = np.concatenate([np.zeros(len(first), int), np.ones(len(second), int),
                                 np.full(np.sum(blocks == 1), 2)])
        coded = coded[order]
    else:
        raise RsmInputError(f"--blocks {options.blocks}: a CCD here is blocked in 2 (factorial | axial) or 3 "
                            "(two factorial halves | axial) blocks")
    alpha = float(np.max(np.abs(coded)))
    return Generated(coded, blocks, info={"blocks": int(options.blocks), "alpha": alpha,
                                          "centre_points_per_block": c}, centres_included=True)
