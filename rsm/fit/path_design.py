"""The path of steepest ascent or descent as the next design to run.

The first step of sequential response-surface work (Box and Wilson; Montgomery, *Design and
Analysis of Experiments*, ch. 11): fit a first-order model near the current conditions, then run
along the path of steepest ascent (or descent) until the response stops improving, and centre the
next design there. ``rsm fit --path ... --path-design NEXT.csv`` writes the path's points after
the centre as a design that ``rsm run`` takes, with the fitted factors' ranges as its sidecar (so a
fit of both designs together codes them alike).
"""
from __future__ import annotations

from ..designs import Design
from ..errors import RsmInputError


def path_response(result, requested: str | None) -> str:
    """The response whose path becomes the design: ``requested``, or the only one fitted."""
    if requested is not None:
        if requested not in result.paths:
            raise RsmInputError(f"--path-response {requested} is not a fitted response "
                                f"(fitted: {', '.join(result.responses)})")
        return requested
    if len(result.paths) != 1:
        raise RsmInputError(f"--path-design: {len(result.paths)} responses have a path "
                            f"({', '.join(result.paths)}); choose one with --path-response")
    return next(iter(result.paths))


def path_design(result, response: str) -> Design:
    """The points of ``response``'s path after the centre (coded distance > 0), in actual units, as
    a :class:`~rsm.designs.Design` over the fit's factors; ``info`` says the direction, the coded
    distances and the predicted response at each point."""
    direction, points = result.paths[response]
    ahead = [p for p in points if p.distance_coded > 0]
    names = [f.name for f in result.factors]
    info = {"response": response, "direction": direction,
            "distances_coded": [float(p.distance_coded) for p in ahead],
            "predicted": [float(p.predicted) for p in ahead]}
    return Design.of_points(result.factors, [dict(zip(names, map(float, p.actual))) for p in ahead],
                            f"path of steepest {direction}", info)
