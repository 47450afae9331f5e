"""A population file and the apples drawn from it.

A population TOML has an optional ``[population]`` table (``name``, ``source``, ``note``, ``extends``;
any other key is refused) and one table
``[params.NAME]`` per solver parameter it varies, with ``dist = KIND`` and that kind's fields
(``rsm.population.distributions``); ``source`` and ``note`` are free text. Parameters it does not
name keep their value (the solver's default or ``--param``). ``[population] extends = "BASE.toml"``
(a path relative to the file) starts from BASE's parameters; the file's own tables add to them or
replace BASE's of the same name, so a variant states only what it changes.

Seeds: apple ``j`` at design row ``i`` takes parameter ``NAME`` from the inverse CDF of the
``j``-th uniform of the stream ``SeedSequence(seed, spawn_key=(i, crc32(NAME)))``. So the apples
depend only on (seed, row, sample index) -- not on the worker count, the order the runs finish, or
the other parameters declared -- and the first N apples of a larger sample are the same N, so a
larger ``--samples`` reuses the runs already in the store. Rows are independent samples (each
design point its own apples), which keeps the per-point binomial counts independent for a fit.
"""
from __future__ import annotations

import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from ..errors import RsmInputError
from . import distributions


@dataclass(frozen=True)
class Population:
    name: str
    path: str
    params: tuple          # ((parameter name, Distribution), ...) in drawing order

    @property
    def names(self) -> tuple:
        return tuple(n for n, _ in self.params)


def _order(dists: dict, where: str) -> tuple:
    """Parameters in file order, each after the ones it reads (``scaled``)."""
    done, out = set(), []

    def visit(name, stack):
        if name in done:
            return
        if name in stack:
            raise RsmInputError(f"{where}: params.{name} depends on itself")
        for need in dists[name].needs:
            if need not in dists:
                raise RsmInputError(f"{where}: params.{name} reads {need!r}, which the population does not draw")
            visit(need, stack | {name})
        done.add(name)
        out.append((name, dists[name]))

    for name in dists:
        visit(name, frozenset())
    return tuple(out)


MAX_EXTENDS = 8   # a chain of bases longer than this is a mistake (or a loop)


def read_population(path, known_params) -> Population:
    """Read and check a population file; every problem is a one-line RsmInputError."""
    path = Path(path)
    head, specs = _read_specs(path, ())
    known = set(known_params)
    dists = {}
    for name, (where_file, spec) in specs.items():
        where = f"population {where_file} params.{name}"
        if name not in known:
            raise RsmInputError(f"{where}: the solver has no parameter {name!r}")
        dists[name] = distributions.make(spec, where)
    name = head.get("name", path.stem)
    return Population(str(name), str(path), _order(dists, f"population {path}"))


TOP_TABLES = ("population", "params")
HEAD_KEYS = ("name", "source", "note", "extends")   # of [population]


def _head(data: dict, path: Path) -> dict:
    """The file's [population] table, checked: a misspelt key (``extend``) would be ignored, and
    the base population it meant silently dropped, so an unknown name is refused like a table's."""
    unknown = sorted(set(data) - set(TOP_TABLES))
    if unknown:
        raise RsmInputError(f"population {path}: unknown table {unknown[0]!r} (expected {', '.join(TOP_TABLES)})")
    head = data.get("population", {})
    if not isinstance(head, dict):
        raise RsmInputError(f"population {path}: population must be a [population] table, not {head!r}")
    unknown = sorted(set(head) - set(HEAD_KEYS))
    if unknown:
        raise RsmInputError(f"population {path}: [population] has no key {unknown[0]!r} "
                            f"(known: {', '.join(HEAD_KEYS)})")
    return head


def _read_specs(path: Path, chain: tuple) -> tuple:
    """The file's [population] table and {parameter: (file, spec)}, its bases' first."""
    if len(chain) > MAX_EXTENDS or path.resolve() in chain:
        raise RsmInputError(f"population {path}: extends loops or chains more than {MAX_EXTENDS} files")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise RsmInputError(f"population {path} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise RsmInputError(f"cannot read population {path}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise RsmInputError(f"population {path} is not valid TOML: {str(exc).splitlines()[0]}") from None
    head = _head(data, path)
    base = head.get("extends")
    specs = {}
    if base is not None:
        if not isinstance(base, str) or not base:
            raise RsmInputError(f"population {path}: extends must be the path of another population file")
        specs = _read_specs(path.parent / base, chain + (path.resolve(),))[1]
    params = data.get("params", {})
    if not isinstance(params, dict) or not (params or specs):
        raise RsmInputError(f"population {path} declares no [params.NAME] table")
    for name, spec in params.items():
        specs.pop(name, None)          # replaced: drawn in this file's order
        specs[name] = (path, spec)
    return head, specs


def uniforms(seed: int, row: int, name: str, n: int) -> np.ndarray:
    """The first ``n`` uniforms in (0, 1) of parameter ``name``'s stream at design row ``row``."""
    ss = np.random.SeedSequence(int(seed), spawn_key=(int(row), zlib.crc32(name.encode("utf-8"))))
    u = np.random.default_rng(ss).random(n)
    return np.clip(u, 1e-12, 1 - 1e-12)   # random() may return exactly 0; a ppf there is -inf


def draw(population: Population, seed: int, row: int, n: int) -> dict:
    """{parameter: array of n draws} for design row ``row``."""
    drawn: dict = {}
    for name, dist in population.params:
        drawn[name] = np.asarray(dist.ppf(uniforms(seed, row, name, n), drawn), float)
    return drawn


def sample_apples(population: Population, seed: int, row: int, n: int) -> list[dict]:
    """The ``n`` apples of design row ``row``: one {parameter: float} per apple, in sample order."""
    if n < 1:
        raise RsmInputError(f"--samples must be at least 1, got {n}")
    drawn = draw(population, seed, row, n)
    return [{name: float(drawn[name][j]) for name in population.names} for j in range(n)]
