"""Experimental designs: standard types through pydoe, and presets from publications.

``make_design(type, factors, args)`` and ``preset_design(name)`` return a :class:`Design`
holding the runs in actual (uncoded) units together with the factors that define the coding.
New design types are new modules in ``rsm.designs.types``; presets in ``rsm.designs.presets``.
"""
from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from ..errors import RsmInputError
from ..factors import Factor, write_sidecar
from . import presets, types


def _modules(package) -> dict:
    found = {}
    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{package.__name__}.{info.name}")
        found[module.NAME] = module
    return found


DESIGN_TYPES = _modules(types)
PRESETS = _modules(presets)


@dataclass(frozen=True, eq=False)
class Design:
    """Runs in actual units (one row per run, in run order) and the factors' ranges."""

    factors: tuple[Factor, ...]
    table: "pd.DataFrame"  # columns: run, then one per factor
    kind: str

    @property
    def coded(self) -> np.ndarray:
        return np.column_stack([f.code(self.table[f.name].to_numpy()) for f in self.factors])

    def write(self, path: str | Path) -> Path:
        """Write the CSV and its factor sidecar (``NAME.factors.json``)."""
        from ..io import write_text_atomic

        path = write_text_atomic(path, self.table.to_csv(index=False, float_format="%.10g"))
        write_sidecar(path, list(self.factors))
        return path


def _options(args=None, **kw):
    base = {"levels": 2, "generator": None, "resolution": None, "face": "circumscribed", "alpha": "rotatable",
            "samples": None, "criterion": None, "seed": None, "center": 0, "replicates": 1}
    if args is not None:
        base.update({k: v for k, v in vars(args).items() if k in base and v is not None})
    base.update(kw)
    return SimpleNamespace(**base)


def make_design(kind: str, factors: list[Factor], args=None, **options) -> Design:
    """A design of type ``kind`` (see DESIGN_TYPES) over ``factors``.

    Options (from ``args`` or keywords): ``center`` centre points added once, ``replicates``
    copies of the whole design, ``seed`` to randomise the run order (and seed LHS), plus the
    type's own options (``levels``, ``generator``, ``resolution``, ``face``, ``alpha``,
    ``samples``, ``criterion``)."""
    if kind not in DESIGN_TYPES:
        raise RsmInputError(f"unknown design type {kind!r}; choose from {', '.join(DESIGN_TYPES)}")
    if not factors:
        raise RsmInputError("a design needs at least one --factor NAME:LOW:HIGH or --factors-file")
    names = [f.name for f in factors]
    if len(set(names)) != len(names):
        raise RsmInputError(f"factor names repeat: {', '.join(names)}")
    opts = _options(args, **options)
    if opts.center < 0 or opts.replicates < 1:
        raise RsmInputError("--center must be >= 0 and --replicates >= 1")
    if opts.seed is not None and opts.seed < 0:
        raise RsmInputError(f"--seed {opts.seed} must be a whole number >= 0")
    from .pydoe_backend import check_design_runs
    check_design_runs(opts.center * opts.replicates, f"--center {opts.center} with --replicates {opts.replicates}")
    check_design_runs(opts.replicates, f"--replicates {opts.replicates}")
    coded = DESIGN_TYPES[kind].coded(len(factors), opts)
    check_design_runs((len(coded) + opts.center) * opts.replicates, f"this {kind} design")
    if opts.center:
        coded = np.vstack([coded, np.zeros((opts.center, len(factors)))])
    coded = np.vstack([coded] * opts.replicates)
    order = np.arange(len(coded))
    if opts.seed is not None:
        order = np.random.default_rng(opts.seed).permutation(len(coded))
    coded = coded[order]
    import pandas as pd  # imported here so that `rsm --help` stays fast

    coded[np.abs(coded) < 1e-12] = 0.0  # clean -0.0 and round-off at the centre
    table = pd.DataFrame({"run": np.arange(1, len(coded) + 1)})
    for j, f in enumerate(factors):
        table[f.name] = f.decode(coded[:, j])
    return Design(tuple(factors), table, kind)


def preset_design(name: str) -> Design:
    if name not in PRESETS:
        raise RsmInputError(f"unknown preset {name!r}; choose from {', '.join(PRESETS)}")
    import pandas as pd

    factors, rows = PRESETS[name].design()
    table = pd.DataFrame(rows, columns=[f.name for f in factors])
    table.insert(0, "run", np.arange(1, len(rows) + 1))
    return Design(tuple(factors), table, f"preset:{name}")
