"""The candidate-effect library: a small registry, one module per kind, found by
rsm.registry.discover (every module here whose name does not start with ``_``). A kind module
declares

    KIND = "log_factor"     # the candidates' kind (unique), as the diagnosis records it
    ORDER = 60              # its place in the library: kinds by ORDER, then name (term 10 ... transform 50)

    def enumerate_candidates(ctx: LibraryContext) -> list[Candidate]:
        ...                 # skipped ones carry a skip_reason

and nothing else is needed: a kind's candidates with ``columns`` are scored and selected like the
terms. A kind whose candidates lie outside the factor space (columns of the data, not functions of
the factors) also declares ``OUTSIDE_FACTOR_SPACE = True``: its candidates then join the detection
family (a partial F test each, Holm-adjusted with the omnibus tests; ``OUTSIDE_KINDS``).
``rsm augment`` carries only the shipped kinds and refuses another by name. A module lacking KIND, ORDER or enumerate_candidates, or repeating a KIND, is
refused in one line naming its file."""
from __future__ import annotations

import sys

from ...registry import discover, is_number, is_text, need
from ._base import Candidate, LibraryContext

_NEEDS = (need("KIND", is_text, "KIND (the candidates' kind, text)"),
          need("ORDER", is_number, "ORDER (a number: its place in the library)"),
          need("enumerate_candidates", callable, "enumerate_candidates(ctx) -> list[Candidate]"))


def _registry() -> dict:
    mods = sorted(discover(sys.modules[__name__], "candidate kind", _NEEDS, key="KIND"),
                  key=lambda m: (m.ORDER, m.__name__))
    return {m.KIND: m for m in mods}


REGISTRY = _registry()
KINDS = tuple(REGISTRY)   # kind order
# the kinds outside the factor space, whose candidates the detection gate tests (rsm.diagnose.detect)
OUTSIDE_KINDS = tuple(k for k, m in REGISTRY.items() if getattr(m, "OUTSIDE_FACTOR_SPACE", False) is True)


def build_library(ctx: LibraryContext) -> list[Candidate]:
    """Every candidate of every kind, in a fixed order (kind order, then enumeration order)."""
    out = []
    for kind in KINDS:
        out.extend(REGISTRY[kind].enumerate_candidates(ctx))
    return out


__all__ = ["Candidate", "LibraryContext", "REGISTRY", "KINDS", "build_library"]
