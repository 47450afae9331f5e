"""Experimental designs: standard types through pydoe, and presets from publications.

``make_design(kind, factors, **options)`` and ``preset_design(name)`` return a :class:`Design`
holding the runs in actual (uncoded) units together with the factors that define the coding.
New design types are new modules in ``rsm.designs.types``; presets in ``rsm.designs.presets``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from ..errors import ExtensionError, RsmInputError
from ..factors import Factor, write_sidecar
from ..registry import discover, file_of, is_text, need
from . import presets, types
from .generated import Generated


_TYPE_NEEDS = (need("NAME", is_text, "NAME (the --type name, text)"), need("HELP", is_text, "HELP (one line of text)"),
               need("coded|generate", callable, "coded(n_factors, options) or generate(factors, options)"))
_PRESET_NEEDS = (need("NAME", is_text, "NAME (the --preset name, text)"), need("HELP", is_text, "HELP (text)"),
                 need("design", callable, "design() -> (factors, rows)"))

DESIGN_TYPES = {m.NAME: m for m in discover(types, "design type", _TYPE_NEEDS, key="NAME")}
PRESETS = {m.NAME: m for m in discover(presets, "design preset", _PRESET_NEEDS, key="NAME")}


@dataclass(frozen=True, eq=False)
class Design:
    """Runs in actual units (one row per run, in run order) and the factors' ranges."""

    factors: tuple[Factor, ...]
    table: "pd.DataFrame"  # columns: run, then one per factor, then ``block`` for a blocked design
    kind: str
    info: dict = field(default_factory=dict)  # what the type reports (D-efficiency, alpha, ...)

    @property
    def coded(self) -> np.ndarray:
        return np.column_stack([f.code(self.table[f.name].to_numpy()) for f in self.factors])

    @property
    def blocks(self) -> np.ndarray | None:
        return self.table["block"].to_numpy() if "block" in self.table.columns else None

    def beyond_ranges(self) -> dict:
        """{factor: (least, largest)} in actual units for each factor whose runs leave its
        [low, high] (a circumscribed CCD's axial points at +-alpha); empty when every run is inside."""
        out = {}
        for f in self.factors:
            v = self.table[f.name].to_numpy(dtype=float)
            lo, hi = float(v.min()), float(v.max())
            span = abs(f.high - f.low)
            if lo < f.low - 1e-9 * span or hi > f.high + 1e-9 * span:   # (the written CSV's round-off is inside)
                out[f.name] = (lo, hi)
        return out

    @classmethod
    def of_points(cls, factors, points: list[dict], kind: str, info: dict | None = None) -> "Design":
        """Given runs (``points``: {factor: value in actual units}, in run order) as a design over
        ``factors``, numbered from 1: the next runs another step chose (a path, an optimum)."""
        import pandas as pd

        table = pd.DataFrame({"run": np.arange(1, len(points) + 1)})
        for f in factors:
            table[f.name] = [float(p[f.name]) for p in points]
        return cls(tuple(factors), table, kind, dict(info or {}))

    def write(self, path: str | Path) -> Path:
        """Write the CSV and its factor sidecar (``NAME.factors.json``)."""
        from ..io import write_text_atomic

        path = write_text_atomic(path, self.table.to_csv(index=False, float_format="%.10g"))
        write_sidecar(path, list(self.factors))
        return path


# the options every type takes (rsm design declares them once; --criterion is lhs's and optimal's)
# (center None: the type's default_center, pydoe's default for Box-Behnken and CCD designs, else 0)
SHARED_OPTIONS = {"criterion": None, "seed": None, "center": None, "replicates": 1}


class _Recorder:
    """Stands in for the argument group a type's add_arguments(group) is given, keeping its actions."""

    def __init__(self):
        import argparse  # the standard library's; rsm design passes a group of its real parser

        self.parser, self.actions = argparse.ArgumentParser(add_help=False), []

    def add_argument(self, *args, **kwargs):
        action = self.parser.add_argument(*args, **kwargs)
        self.actions.append(action)
        return action


def _type_options() -> dict:
    """Every option make_design takes, with its default (None: the type's own default or "not
    used"): the shared ones, then each type's, read from its own add_arguments (the option's
    ``dest`` and argparse default), so a type's options are declared in its module only."""
    options, owner = dict(SHARED_OPTIONS), {dest: "rsm design" for dest in SHARED_OPTIONS}
    for module in DESIGN_TYPES.values():
        if not hasattr(module, "add_arguments"):
            continue
        recorder = _Recorder()
        try:
            module.add_arguments(recorder)
        except Exception as exc:  # noqa: BLE001 - a broken declaration is told in one line
            raise ExtensionError(f"design type {file_of(module)}: add_arguments(group) failed: "
                                 f"{type(exc).__name__}: {exc}") from exc
        for action in recorder.actions:
            flag = action.option_strings[0] if action.option_strings else action.dest
            if action.dest in owner:
                raise ExtensionError(f"design type {file_of(module)} declares {flag}, which {owner[action.dest]} "
                                     "declares too; an option two types share is declared once, in "
                                     "rsm/cli/commands/design.py (as --criterion is)")
            owner[action.dest] = f"design type {module.NAME}"
            options[action.dest] = action.default
    return options


DESIGN_OPTIONS = _type_options()


def _options(options: dict) -> SimpleNamespace:
    unknown = sorted(set(options) - set(DESIGN_OPTIONS))
    if unknown:
        raise RsmInputError(f"unknown design option(s) {', '.join(unknown)}; choose from {', '.join(DESIGN_OPTIONS)}")
    return SimpleNamespace(**{**DESIGN_OPTIONS, **{k: v for k, v in options.items() if v is not None}})


def make_design(kind: str, factors: list[Factor], **options) -> Design:
    """A design of type ``kind`` (see DESIGN_TYPES) over ``factors``.

    Options (keywords; None or absent means the default in ``DESIGN_OPTIONS``): ``center`` centre
    points added once (per block for a blocked design), ``replicates`` copies of the whole design,
    ``seed`` to randomise the run order (within blocks; it also seeds LHS and the optimal-design
    starts), plus the type's own options (``levels``, ``generator``, ``resolution``, ``face``,
    ``alpha``, ``samples``, ``criterion``, ``blocks``, ``runs``, ``model``, ``constraint``,
    ``candidate_levels``, ``augment``, ``new_block``, ``starts``)."""
    if kind not in DESIGN_TYPES:
        raise RsmInputError(f"unknown design type {kind!r}; choose from {', '.join(DESIGN_TYPES)}")
    opts = _options(options)
    module = DESIGN_TYPES[kind]
    if not factors and hasattr(module, "default_factors"):
        factors = module.default_factors(opts)
    if not factors:
        raise RsmInputError("a design needs at least one --factor NAME:LOW:HIGH or --factors-file")
    names = [f.name for f in factors]
    if len(set(names)) != len(names):
        raise RsmInputError(f"factor names repeat: {', '.join(names)}")
    if opts.center is None:
        opts.center = int(module.default_center(len(factors), opts)) if hasattr(module, "default_center") else 0
    if opts.center < 0 or opts.replicates < 1:
        raise RsmInputError("--center must be >= 0 and --replicates >= 1")
    if opts.seed is not None and opts.seed < 0:
        raise RsmInputError(f"--seed {opts.seed} must be a whole number >= 0")
    from .pydoe_backend import centre_run_count, check_design_runs
    check_design_runs(opts.center * opts.replicates, f"--center {opts.center} with --replicates {opts.replicates}")
    check_design_runs(opts.replicates, f"--replicates {opts.replicates}")
    out = module.generate(list(factors), opts) if hasattr(module, "generate") else module.coded(len(factors), opts)
    gen = out if isinstance(out, Generated) else Generated(np.asarray(out, dtype=float))
    coded, blocks = gen.coded, gen.blocks
    if coded.ndim != 2 or coded.shape[1] != len(factors) or not np.all(np.isfinite(coded)):
        shape = "x".join(map(str, coded.shape))
        raise ExtensionError(f"design type {file_of(module)} returned coded runs of shape {shape}"
                             f"{'' if np.all(np.isfinite(coded)) else ' with non-finite values'}; "
                             f"it must return finite (runs, {len(factors)}) values, one column per factor")
    check_design_runs((len(coded) + opts.center) * opts.replicates, f"this {kind} design")
    n_fixed = 0 if gen.fixed_actual is None else len(gen.fixed_actual)
    if n_fixed and (opts.center or opts.replicates > 1):
        raise RsmInputError("--center and --replicates do not apply to --augment (add the runs you need with --runs)")
    if opts.center and not gen.centres_included:
        coded = np.vstack([coded, np.zeros((opts.center, len(factors)))])
    if blocks is not None and opts.replicates > 1:
        raise RsmInputError("--replicates does not apply to a blocked design; replicate by running more blocks")
    coded = np.vstack([coded] * opts.replicates)
    order = np.arange(len(coded))
    if opts.seed is not None and not n_fixed:
        rng = np.random.default_rng(opts.seed)
        if blocks is None:
            order = rng.permutation(len(coded))
        else:  # randomised within each block; the blocks are run one after the other
            order = np.concatenate([rng.permutation(np.flatnonzero(blocks == b)) for b in np.unique(blocks)])
    coded = coded[order]
    import pandas as pd  # imported here so that `rsm --help` stays fast

    coded[np.abs(coded) < 1e-12] = 0.0  # clean -0.0 and round-off at the centre
    table = pd.DataFrame({"run": np.arange(1, len(coded) + 1)})
    for j, f in enumerate(factors):
        table[f.name] = f.decode(coded[:, j])
    if n_fixed:
        labels = list(gen.fixed_labels) if gen.fixed_labels else list(range(1, n_fixed + 1))
        numeric = [v for v in labels if isinstance(v, (int, np.integer))]
        first_new = (max(numeric) if numeric else n_fixed) + 1
        table["run"] = labels + list(range(first_new, first_new + len(coded) - n_fixed))
        for j, f in enumerate(factors):  # the existing runs verbatim: never moved, not even by round-off
            table.loc[: n_fixed - 1, f.name] = gen.fixed_actual[:, j]
    if blocks is not None:
        table["block"] = np.asarray(blocks)[order] + 1
    elif gen.block_labels:
        table["block"] = [gen.block_labels[i] for i in order]
    info = dict(gen.info)
    info["centre_points"] = centre_run_count(coded)   # every centre run, the type's own included
    if hasattr(module, "MODEL"):
        info.update(_estimability(coded, table.get("block"), [f.name for f in factors], module.MODEL))
    return Design(tuple(factors), table, kind, info)


def _estimability(coded: np.ndarray, blocks, names: list[str], model: str) -> dict:
    """``{"model": ...}`` and, when the runs cannot estimate that model (and blocks), the labels of
    the columns they cannot tell apart under ``"aliased"``."""
    from ..terms import aliased_columns, model_matrix, model_terms, term_label

    terms = model_terms(len(names), model)
    X = model_matrix(coded, terms)
    labels = ["intercept"] + [term_label(t, names) for t in terms]
    if blocks is not None:
        text = np.asarray([str(b) for b in blocks])
        levels = sorted(set(text))
        X = np.column_stack([X] + [(text == lev).astype(float) for lev in levels[1:]])
        labels += [f"block {lev}" for lev in levels[1:]]
    if X.shape[0] <= X.shape[1]:
        return {"model": model, "aliased": labels}
    missing, aliased = aliased_columns(X, labels)
    return {"model": model, **({"aliased": aliased} if missing else {})}


def preset_design(name: str) -> Design:
    if name not in PRESETS:
        raise RsmInputError(f"unknown preset {name!r}; choose from {', '.join(PRESETS)}")
    import pandas as pd

    factors, rows = PRESETS[name].design()
    table = pd.DataFrame(rows, columns=[f.name for f in factors])
    table.insert(0, "run", np.arange(1, len(rows) + 1))
    return Design(tuple(factors), table, f"preset:{name}")
