"""Fuzz harness (issue 17): generated hostile inputs through the CLI's entry function, in-process.

Property, for every example: ``rsm`` returns exit 0 with valid output, or exit 2 with exactly one
stderr line of ours (``rsm COMMAND: error: ...``; argparse's usage + error for malformed options),
no traceback, no Python warning, and no file created or changed (the example's whole folder is
hashed before and after). A run that takes longer than ``HANG_S`` counts as a hang.

Fixed example counts and ``derandomize=True`` make every CI run the same (no example database).
The real FE solver is never run: solver parameters go through ``rsm solve`` on a no-load case
(rejected or answered before any physics), and campaigns use the test double.
Run with ``--hypothesis-show-statistics`` to see the examples and timings per command.
"""
from __future__ import annotations

import contextlib
import copy
import csv
import io
import json
import math
import os
import re
import signal
import sqlite3
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from doubles.harness import FAKE
from hostile_support import one_line_error, run_main, tree
from rsm.reference import read_table

HANG_S = 20
# A deeper search outside CI: RSM_FUZZ_SCALE=10 runs ten times the examples, and RSM_FUZZ_RANDOM=1
# draws them at random (with pytest --hypothesis-seed=N to repeat) instead of the fixed sequence.
SCALE = float(os.environ.get("RSM_FUZZ_SCALE", "1"))
RANDOM = os.environ.get("RSM_FUZZ_RANDOM") == "1"


def _settings(n: int):
    return settings(max_examples=max(1, int(n * SCALE)), derandomize=not RANDOM, deadline=None, database=None,
                    print_blob=False,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.filter_too_much])


class _Hang(BaseException):  # not an Exception: the solver turns those into status failed
    pass


@contextlib.contextmanager
def _time_limit(seconds: int):
    def alarm(signum, frame):
        raise _Hang(f"no answer within {seconds} s")
    old = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def _strict_json(path: Path):
    def refuse(token):
        raise ValueError(f"non-standard JSON constant {token}")
    return json.loads(path.read_text(), parse_constant=refuse)


def check(argv, work: Path, valid_output=None, allowed=(0, 2)):
    """Run ``rsm ARGV`` in ``work`` and assert the property; returns the outcome."""
    before = tree(work)
    with _time_limit(HANG_S):
        res = run_main(argv)
    if isinstance(res.exception, _Hang):
        raise AssertionError(f"hang: rsm {' '.join(map(str, argv))[:300]}")
    assert res.exception is None, (f"exception escaped: {type(res.exception).__name__}: {res.exception}"[:600],
                                   argv)
    assert "Traceback" not in res.err, res.err[-2000:]
    noisy = [f"{w.category.__name__}: {w.message}" for w in res.warnings]
    assert not noisy, f"Python warnings on stderr: {noisy[:3]}"
    assert res.code in allowed, (res.code, res.err[-500:])
    event(f"exit {res.code}")
    if res.code == 2:
        import re
        event("error: " + re.sub(r"'[^']*'|\S*/\S*|[-+.\de]+", "_", res.err_lines[-1].split("error: ", 1)[-1])[:50])
    if res.code == 2:
        if res.err.startswith("usage: rsm"):  # argparse: usage line + "rsm CMD: error: ..."
            assert res.err_lines[-1].startswith(f"rsm {argv[0]}: error: "), res.err
        else:
            problem = one_line_error(res, argv[0])
            assert problem is None, problem
        assert tree(work) == before, f"exit 2 but files changed: {res.err_lines}"
    elif res.code == 0 and valid_output is not None:
        valid_output(res)
    return res


@contextlib.contextmanager
def workdir():
    with tempfile.TemporaryDirectory(prefix="rsm-fuzz-") as d:
        yield Path(d)


# ---------------------------------------------------------------- generated CSV files

PLAUSIBLE = st.floats(min_value=-50, max_value=50, allow_nan=False).map(lambda v: f"{v:.4g}")
HOSTILE_NUMBERS = st.sampled_from(["", " ", "n/a", "NA", "nan", "NaN", "inf", "-inf", "Infinity", "1e999", "-1e999",
                                   "1e308", "-1.7e308", "5e-324", "1e-320", "1e150", "1e200", "0", "-0", "1e15",
                                   "9007199254740993", "0x10", "1,5", "1.5.2", "true", "abc", '"', "'", "١٢", "½"])
CELL = st.one_of(HOSTILE_NUMBERS, HOSTILE_NUMBERS, st.text(max_size=6),
                 st.floats().map(repr), st.integers(min_value=-10**25, max_value=10**25).map(str))
COLUMN_NAMES = st.sampled_from(["a", "b", "y", "a", "y", "z", "status", "run", "", " a ", "a.1", "Unnamed: 0",
                                "é", "y\n", "a,b", '"y"'])


def _plausible(low, high):
    return st.floats(min_value=low, max_value=high, allow_nan=False).map(lambda v: f"{v:.4g}")


FIT_COLUMNS = {"a": _plausible(-50, 50), "b": _plausible(-50, 50), "y": _plausible(-50, 50)}
DESIGN_COLUMNS = {"run": st.integers(1, 99).map(str), "angle_deg": _plausible(0, 180),
                  "pull_mm_s": _plausible(0, 20), "twist_rad_s": _plausible(0, 4)}


@st.composite
def csv_files(draw, base=FIT_COLUMNS):
    """Bytes of a CSV: mostly plausible, then hostile edits: columns of any names (repeated,
    missing), cells of any kind, whole columns constant or scaled to extremes, several encodings,
    delimiters and line ends, truncation."""
    names = list(base)
    # half the files are a clean table with at most a few hostile edits, so that many examples get
    # past the reader into the fit, the diagnosis or the campaign; the others are hostile throughout
    clean = draw(st.booleans())
    if clean:
        columns = names
        n_rows = draw(st.sampled_from([8, 10, 12, 16]))
    else:
        columns = draw(st.one_of(st.just(names), st.just(names + ["status"]),
                                 st.lists(COLUMN_NAMES, min_size=1, max_size=5),
                                 st.lists(COLUMN_NAMES, min_size=1, max_size=2).map(lambda extra: names + extra)))
        n_rows = draw(st.sampled_from([6, 10, 16, 8, 12, 0, 1, 2, 4]))
    plausible = {**{c: PLAUSIBLE for c in columns}, **base, "status": st.sampled_from(["ok"] * 6 + ["failed", ""])}
    rows = [[draw(plausible[c]) for c in columns] for _ in range(n_rows)]
    if rows and columns:
        for _ in range(draw(st.sampled_from([0, 0, 1] if clean else [0, 0, 0, 1, 1, 2, 4]))):  # hostile cells
            rows[draw(st.integers(0, n_rows - 1))][draw(st.integers(0, len(columns) - 1))] = draw(CELL)
        j = draw(st.integers(0, len(columns) - 1))
        change = draw(st.sampled_from([None] * 5 + ["constant", "zero", "big", "tiny", "offset", "ragged"]))
        for row in rows:
            if change == "ragged":
                row.append(draw(CELL)) if draw(st.booleans()) else row.pop()
                break
            try:
                value = float(row[j])
            except (ValueError, IndexError):
                continue
            if change in ("constant", "zero"):
                row[j] = "5" if change == "constant" else "0"
            elif change in ("big", "tiny", "offset"):
                scaled = {"big": value * 1e299, "tiny": value * 1e-310, "offset": value + 1e16}[change]
                row[j] = repr(scaled)
    delimiter = "," if clean else draw(st.sampled_from([","] * 10 + [";", "\t"]))
    line_end = draw(st.sampled_from(["\n", "\n", "\r\n"]))
    buf = io.StringIO()
    writer = csv.writer(buf, delimiter=delimiter, lineterminator=line_end)
    writer.writerow(columns)
    writer.writerows(rows)
    text = buf.getvalue()
    encoding = "utf-8" if clean else draw(st.sampled_from(["utf-8"] * 4 + ["utf-8-sig", "utf-16", "latin-1",
                                                                          "cp1252"]))
    data = text.encode(encoding, errors="replace")
    if not clean and draw(st.integers(0, 7)) == 0:
        data = data[: draw(st.integers(0, len(data)))]  # truncated mid-way
    return data


SIDECARS = st.one_of(st.none(), st.none(), st.none(), st.just(b'{"factors": [{"name": "a", "low": -50, "high": 50}, '
                                        b'{"name": "b", "low": -50, "high": 50}]}'),
                     st.sampled_from([b"", b"{", b"[]", b'{"factors": 3}', b'{"factors": [{"name": 1}]}',
                                      b'{"factors": [{"name": "a", "low": 1, "high": 1}]}',
                                      b'{"factors": [{"name": "a", "low": NaN, "high": 1}]}',
                                      b'{"factors": [{"name": "a", "low": 0, "high": 1}, '
                                      b'{"name": "a", "low": 0, "high": 2}]}', "[".encode() * 5000]))


def _fit_output_ok(out: Path, response: str):
    def ok(res):
        doc = _strict_json(out)
        assert response in doc["responses"], doc.keys()
    return ok


@_settings(100)
@given(data=csv_files(), sidecar=SIDECARS, model=st.sampled_from(["linear", "2fi"]),
       report=st.booleans())
def test_fuzz_fit_on_generated_csv(data, sidecar, model, report):
    with workdir() as work:
        (work / "data.csv").write_bytes(data)
        if sidecar is not None:
            (work / "data.factors.json").write_bytes(sidecar)
        out = work / "out" / "fit.json"
        argv = ["fit", work / "data.csv", "--factors", "a,b", "--response", "y", "--model", model,
                "--json", out, "-q"] + (["--report-dir", work / "out" / "rep"] if report else [])
        check(argv, work, _fit_output_ok(out, "y"))


@_settings(20)
@given(data=csv_files())
def test_fuzz_diagnose_on_generated_csv(data):
    with workdir() as work:
        (work / "data.csv").write_bytes(data)
        out = work / "out" / "diagnose.json"
        check(["diagnose", work / "data.csv", "--factors", "a,b", "--response", "y", "--base", "linear",
               "--cv-folds", "4", "--cv-repeats", "1", "--max-effects", "1", "--json", out], work,
              lambda res: _strict_json(out))


# ---------------------------------------------------------------- mutations of a fit JSON

FACTORS3 = "angle_deg,pull_mm_s,twist_rad_s"


@pytest.fixture(scope="module")
def fit_document(tmp_path_factory):
    """A real fit JSON (linear models of Table 6), the seed of every mutation."""
    work = tmp_path_factory.mktemp("fit")
    read_table("table6_runs.csv").drop(columns=["order"]).to_csv(work / "t6.csv", index=False)
    res = run_main(["fit", work / "t6.csv", "--factors", FACTORS3, "--response", "force_N", "--response", "time_s",
                    "--model", "linear", "--json", work / "fit.json", "-q"])
    assert res.code == 0, res.err
    doc = json.loads((work / "fit.json").read_text())
    doc.pop("data_path", None)  # the search's hull check would read the CSV: keep examples independent
    return doc


JSON_VALUES = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(min_value=-10**30, max_value=10**30),
              st.floats(), st.sampled_from([0, 1, -1, 1e308, -1e308, 5e-324, 1e300]), st.text(max_size=5)),
    lambda inner: st.one_of(st.lists(inner, max_size=3), st.dictionaries(st.text(max_size=4), inner, max_size=3)),
    max_leaves=6)
USED = ("factors", "responses", "model", "terms", "coef_coded", "cov_coded", "sigma", "df_resid", "name", "low",
        "high", "data_path")


def _slots(node, used_only=True):
    """Every (container, key) below ``node`` on the paths optimise and diagnose read."""
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, value in items:
        if isinstance(node, dict) and used_only and key not in USED and not isinstance(value, dict):
            continue
        if isinstance(node, dict) and key in ("anova", "diagnostics", "coefficients", "box_cox", "equation", "fit"):
            continue
        yield node, key
        yield from _slots(value, used_only)


def _mutate_values(draw, doc, used_only: bool = True):
    """A copy of ``doc`` with up to three values replaced, deleted, wrapped in a list, scaled or perturbed."""
    doc = copy.deepcopy(doc)
    for _ in range(draw(st.sampled_from([0, 1, 1, 1, 2, 3]))):
        slots = list(_slots(doc, used_only))
        if not slots:
            break
        container, key = draw(st.sampled_from(slots))
        action = draw(st.sampled_from(["replace", "replace", "delete", "wrap", "scale", "perturb", "perturb"]))
        if action == "replace":
            container[key] = draw(JSON_VALUES)
        elif action == "delete":
            del container[key]
        elif action == "wrap":
            container[key] = [container[key]]
        elif isinstance(container[key], (int, float)) and not isinstance(container[key], bool):
            factors = [1e300, -1e300, 1e-300, 0, float("nan")] if action == "scale" else [1.0001, 0.5, 2, -1, 10]
            container[key] = container[key] * draw(st.sampled_from(factors))
    return doc


@st.composite
def mutated_fits(draw, doc):
    text = json.dumps(_mutate_values(draw, doc))
    raw = draw(st.integers(min_value=0, max_value=19))
    if raw == 0:
        text = text[: draw(st.integers(0, len(text)))]
    elif raw == 1:
        text = "[" * draw(st.integers(60, 5000)) + text
    data = text.encode()
    if raw == 2:
        data = text.encode("utf-16")
    return data


def _optimise_output_ok(out: Path):
    def ok(res):
        doc = _strict_json(out)
        assert doc["solutions"], "no solutions"
        for s in doc["solutions"]:
            d = s["desirability"]["overall"]
            assert isinstance(d, float) and 0.0 <= d <= 1.0, f"D = {d!r}"
    return ok


@_settings(60)
@given(data=st.data())
def test_fuzz_optimise_on_mutated_fit_json(fit_document, data):
    blob = data.draw(mutated_fits(fit_document))
    with workdir() as work:
        (work / "fit.json").write_bytes(blob)
        out = work / "out" / "opt.json"
        check(["optimise", work / "fit.json", "--goal", "force_N=min:0:30", "--no-plot", "--solutions", "2",
               "--json", out, "-q"], work, _optimise_output_ok(out))


# ---------------------------------------------------------------- goal, bound, constraint, sweep strings

RESPONSES = ["force_N", "time_s"]
FACTOR_RANGES = {"angle_deg": (0, 90), "pull_mm_s": (0, 10), "twist_rad_s": (0, 3.14)}
HOSTILE_NAMES = st.sampled_from(["nope", "", "force_N ", "__import__('os')", "a.b", "Force_N", "1x"])
NAMES = st.one_of(st.sampled_from(RESPONSES + list(FACTOR_RANGES)), HOSTILE_NAMES)
HOSTILE_NUMBER_TEXT = st.sampled_from(["1e999", "-1e999", "nan", "inf", "1e308", "5e-324", "", " ", "x", "1e-320",
                                       "1e15", "1e300", "-0", "0x1", "1_0"])
NUMBERS = st.one_of(st.floats(min_value=-100, max_value=100, allow_nan=False).map(lambda v: f"{v:.3g}"),
                    st.floats(min_value=0, max_value=30, allow_nan=False).map(lambda v: f"{v:.3g}"),
                    HOSTILE_NUMBER_TEXT)
KINDS = st.sampled_from(["min", "max", "target", "in_range", "min", "max", "minimize", "", "MIN"])
JUNK = st.text(alphabet="0123456789.eE+-*/()<>=:,_ abcxyz_N", max_size=30)


def _in_range(name):
    low, high = FACTOR_RANGES.get(name, (0, 30))
    return st.floats(min_value=low, max_value=high, allow_nan=False).map(lambda v: f"{v:.3g}")


@st.composite
def goals(draw):
    """A response goal: mostly well formed with plausible limits, sometimes hostile parts or junk."""
    form = draw(st.sampled_from(["good", "good", "good", "hostile", "junk"]))
    if form == "junk":
        return draw(JUNK)
    if form == "good":
        name, kind = draw(st.sampled_from(RESPONSES)), draw(st.sampled_from(["min", "max", "in_range", "target"]))
        lo = draw(st.integers(0, 20))
        hi = lo + draw(st.integers(2, 20))
        parts = [lo, (lo + hi) / 2, hi] if kind == "target" else [lo, hi]
        return f"{name}={kind}:{':'.join(f'{v:g}' for v in parts)}"
    parts = [draw(NUMBERS) for _ in range(draw(st.integers(1, 4)))]
    return f"{draw(NAMES)}={draw(KINDS)}:{':'.join(parts)}"


@st.composite
def bounds(draw):
    name = draw(NAMES)
    if draw(st.booleans()):
        low, high = FACTOR_RANGES.get(name, (0, 30))
        lo = low + (high - low) * draw(st.integers(0, 5)) / 10
        return f"{name}={lo:g}:{lo + (high - low) * draw(st.integers(1, 5)) / 10:g}"
    return draw(st.one_of(st.just(f"{name}={draw(NUMBERS)}:{draw(NUMBERS)}"), JUNK))


@st.composite
def constraints(draw):
    terms = [f"{draw(NUMBERS)}*{draw(NAMES)}" for _ in range(draw(st.integers(1, 3)))]
    depth = draw(st.sampled_from([0, 0, 0, 1, 3, 50, 51, 400]))
    expr = "(" * depth + " + ".join(terms) + ")" * depth
    rel = draw(st.sampled_from(["<=", ">=", "<=", "<", "=", "==", "!=", ""]))
    return draw(st.one_of(st.just(f"{expr} {rel} {draw(NUMBERS)}"), st.just(f"{expr} {rel} {draw(NUMBERS)}"), JUNK))


@st.composite
def sweeps(draw):
    param = draw(st.sampled_from(["lower", "upper", "target", "weight", "importance", "nope", ""]))
    steps = draw(st.sampled_from(["2", "3", "2", "0", "1", "-1", "1e9", "2.5", "x", "102"]))
    return draw(st.one_of(st.just(f"{draw(NAMES)}.{param}={draw(NUMBERS)}:{draw(NUMBERS)}:{steps}"), JUNK))


@st.composite
def points(draw):
    names = draw(st.one_of(st.just(list(FACTOR_RANGES)), st.lists(NAMES, min_size=1, max_size=4)))
    items = [f"{n}={draw(st.one_of(_in_range(n), NUMBERS))}" for n in names]
    return draw(st.one_of(st.just(",".join(items)), st.just(",".join(items)), JUNK))


@st.composite
def option_sets(draw):
    """Options of rsm optimise: usually one kind hostile and the rest well formed, sometimes all at once."""
    which = draw(st.sampled_from(["goal", "bound", "constraint", "sweep", "at", "all"]))
    fuzz = {k: which in (k, "all") for k in ("goal", "bound", "constraint", "sweep", "at")}
    opts = [("--goal", draw(goals()) if fuzz["goal"] else "force_N=min:0:30")]
    if fuzz["bound"]:
        opts += [("--bound", b) for b in draw(st.lists(bounds(), min_size=1, max_size=2))]
    if fuzz["constraint"]:
        opts += [("--constraint", c) for c in draw(st.lists(constraints(), min_size=1, max_size=2))]
    if fuzz["sweep"]:
        opts.append(("--sweep", draw(sweeps())))
    if fuzz["at"]:
        opts.append(("--at", draw(points())))
    return opts


@_settings(100)
@given(options=option_sets(), extrapolate=st.booleans())
def test_fuzz_optimise_goal_bound_constraint_sweep_strings(fit_document, options, extrapolate):
    with workdir() as work:
        (work / "fit.json").write_text(json.dumps(fit_document))
        out = work / "out" / "opt.json"
        argv = ["optimise", work / "fit.json", "--no-plot", "--solutions", "2", "--json", out, "-q"]
        for flag, value in options:
            argv += [flag, value]
        if extrapolate:
            argv.append("--allow-extrapolation")
        check(argv, work, _optimise_output_ok(out))


# ---------------------------------------------------------------- solver parameter values

SOLVER_KEYS = st.sampled_from(["viscosity_s", "t_max_s", "step_scale", "newton_tol", "mixed_mode_law",
                               "fruit_tilt_free", "stalk_length_mm", "separation_damage", "nope", "", " ",
                               "viscosity_s ", "__class__"])
VALUES = st.one_of(NUMBERS, st.sampled_from(["power", "bk", "true", "false", "null", "[1]", "{}", '"1"', "1=2",
                                             "1e-300", "-0"]), st.text(max_size=6))
SPEEDS = st.one_of(st.just("0"), st.just("0"), st.sampled_from(["-1", "1e300", "1000.0001", "nan", "inf", "x", "",
                                                               "1e-320"]))


def _would_solve(angle, pull, twist) -> bool:
    """True when the real solver would do physics (every value valid and some speed non-zero)."""
    try:
        values = [float(v) for v in (angle, pull, twist)]
    except ValueError:
        return False
    if not all(math.isfinite(v) for v in values):
        return False
    a, p, t = values
    return 0 <= a <= 180 and 0 <= p <= 1000 and 0 <= t <= 1000 and (p > 0 or t > 0)


@_settings(60)
@given(params=st.lists(st.tuples(SOLVER_KEYS, VALUES), max_size=3),
       angle=st.sampled_from(["0", "90", "45", "180", "181", "-1", "nan", "x", "1e300"]),
       pull=SPEEDS, twist=SPEEDS, equals=st.booleans())
def test_fuzz_solve_parameters_on_a_no_load_case(params, angle, pull, twist, equals):
    assume(not _would_solve(angle, pull, twist))  # the real solver is never run: no physics in the fuzz
    with workdir() as work:
        out = work / "out" / "solve.json"
        argv = ["solve", f"--angle-deg={angle}", f"--pull-mm-s={pull}", f"--twist-rad-s={twist}", "--json", out,
                "--fidelity", "coarse"]
        for key, value in params:
            argv += ["--param", f"{key}={value}" if equals else f"{key}{value}"]
        check(argv, work, lambda res: _strict_json(out))


# ---------------------------------------------------------------- rsm run: designs, parameters, stores

DESIGN_HEADER = "run,angle_deg,pull_mm_s,twist_rad_s\n"
NO_LOAD_DESIGN = DESIGN_HEADER + "1,30,0,0\n2,60,0,0\n"


def _run_output_ok(out: Path):
    def ok(res):
        lines = out.read_text().splitlines()
        assert lines[0].endswith("force_N,time_s,status,reason,run_key,outcome") and len(lines) > 1
    return ok


@_settings(20)
@given(data=csv_files(base=DESIGN_COLUMNS))
def test_fuzz_run_on_generated_designs(data):
    with workdir() as work:
        (work / "d.csv").write_bytes(data)
        out = work / "out" / "r.csv"
        check(["run", work / "d.csv", "-o", out, "--solver", FAKE, "--workers", "1", "--timeout-s", "10"], work,
              _run_output_ok(out), allowed=(0, 1, 2))


FAKE_KEYS = st.sampled_from(["stiffness_N_mm", "strength_N", "viscosity_s", "no_sep_at_angle_deg", "nope", ""])


@_settings(15)
@given(params=st.lists(st.tuples(FAKE_KEYS, VALUES), min_size=1, max_size=2))
def test_fuzz_run_parameters(params):
    with workdir() as work:
        (work / "d.csv").write_text(NO_LOAD_DESIGN)
        out = work / "out" / "r.csv"
        argv = ["run", work / "d.csv", "-o", out, "--solver", FAKE, "--workers", "1", "--timeout-s", "10"]
        for key, value in params:
            argv += ["--param", f"{key}={value}"]
        check(argv, work, _run_output_ok(out), allowed=(0, 1, 2))


COLUMN_TYPES = st.sampled_from(["", "TEXT", "INTEGER", "REAL", "BLOB", "TEXT PRIMARY KEY", "TEXT NOT NULL"])
TABLE_NAMES = st.sampled_from(["runs", "attempts", "claims", "other", "Runs", "sqlite_stat1x"])
STORE_COLUMNS = st.sampled_from(["run_key", "status", "inputs_json", "a", "b", "force_N", "owner", "expires_at"])


@st.composite
def store_files(draw):
    """Bytes of a file given as --store: another program's SQLite database (tables of any shape, any
    user_version, journal mode), an rsm store of another version, or bytes that are not SQLite."""
    kind = draw(st.sampled_from(["sqlite", "sqlite", "sqlite", "ours", "bytes", "magic"]))
    if kind == "bytes":
        return draw(st.binary(max_size=300))
    if kind == "magic":
        return b"SQLite format 3\x00" + draw(st.binary(max_size=200))
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "s.sqlite"
        if kind == "ours":
            from rsm.runs.store import RunStore
            RunStore(path).close()
        db = sqlite3.connect(path)
        if draw(st.booleans()):
            db.execute("PRAGMA journal_mode = DELETE")
        for _ in range(draw(st.integers(0, 3) if kind == "sqlite" else st.integers(0, 1))):
            table = draw(TABLE_NAMES)
            cols = draw(st.lists(STORE_COLUMNS, min_size=1, max_size=4, unique=True))
            decl = ", ".join(f"{c} {draw(COLUMN_TYPES)}" for c in cols)
            with contextlib.suppress(sqlite3.DatabaseError):
                db.execute(f"CREATE TABLE {table} ({decl})")
        version = draw(st.sampled_from([0, 0, 1, 2, 99, -1]) if kind == "sqlite" else st.sampled_from([1, 1, 0, 2]))
        db.execute(f"PRAGMA user_version = {version}")
        db.commit()
        db.close()
        data = path.read_bytes()
    if draw(st.integers(0, 5)) == 0:
        data = data[: draw(st.integers(0, len(data)))]
    return data


@_settings(25)
@given(store=store_files())
def test_fuzz_run_with_store_files_of_other_shapes(store):
    with workdir() as work:
        (work / "d.csv").write_text(NO_LOAD_DESIGN)
        (work / "s.sqlite").write_bytes(store)
        out = work / "out" / "r.csv"
        check(["run", work / "d.csv", "-o", out, "--store", work / "s.sqlite", "--solver", FAKE, "--workers", "1",
               "--timeout-s", "10"], work, _run_output_ok(out), allowed=(0, 2))


# ---------------------------------------------------------------- rsm design: options and factor files

FACTOR_SPECS = st.one_of(st.sampled_from(["a:0:1", "b:-5:5", "c:10:20", "d:0:90"]),
                         st.sampled_from(["b:-5:5", "c:10:20", "d:0:90", "a:0:1"]),
                         st.sampled_from(["c:10:20", "d:0:90", "a:0:1", "b:-5:5"]),
                         st.builds(lambda n, lo, hi: f"{n}:{lo}:{hi}", st.sampled_from(["a", "b", "c", "a", "1x", ""]),
                                   NUMBERS, NUMBERS), JUNK)
TOML_VALUES = st.sampled_from(['0', '1', '"zero"', 'true', '[1]', '{a = 1}', '1e999', 'nan', 'inf', '1e300', '-1e300',
                               '"1"', '1979-05-27', '0x10'])


DESIGN_OPTION_VALUES = {"--levels": "3", "--generator": "a b ab", "--resolution": "3", "--center": "2",
                        "--replicates": "2", "--samples": "12", "--seed": "7", "--alpha": "orthogonal",
                        "--face": "inscribed", "--criterion": "maximin"}


@st.composite
def factor_tomls(draw):
    lines = []
    for _ in range(draw(st.integers(0, 3))):
        lines.append(f"[factors.{draw(st.sampled_from(['a', 'b', 'a', '1x', 'x y', chr(233)]))}]")
        for key in draw(st.lists(st.sampled_from(["low", "high", "low", "high", "mid"]), max_size=3)):
            lines.append(f"{key} = {draw(TOML_VALUES)}")
    text = "\n".join(lines) + "\n"
    return draw(st.one_of(st.just(text), st.just("[factors]\n" + text), JUNK))


@_settings(60)
@given(kind=st.sampled_from(["full-factorial", "fractional-factorial", "ccd", "box-behnken", "lhs"]),
       factors=st.lists(FACTOR_SPECS, min_size=1, max_size=4, unique=True),
       toml=st.one_of(st.none(), st.none(), factor_tomls()),
       options=st.lists(st.sampled_from(["--levels", "--generator", "--resolution", "--center", "--replicates",
                                         "--samples", "--seed", "--alpha", "--face", "--criterion"]).flatmap(
           lambda flag: st.tuples(st.just(flag), st.one_of(st.just(DESIGN_OPTION_VALUES[flag]), st.sampled_from(
               ["2", "3", "0", "-1", "100000", "1e9", "a b ab", "a b z", "a a", "x", "", "rotatable", "faced"]),
               st.integers(-5, 10**7).map(str)))), max_size=3))
def test_fuzz_design_options_and_factor_files(kind, factors, toml, options):
    with workdir() as work:
        out = work / "out" / "d.csv"
        argv = ["design", "--type", kind, "-o", out]
        for f in factors:
            argv.append(f"--factor={f}")
        if toml is not None:
            (work / "f.toml").write_text(toml)
            argv += ["--factors-file", work / "f.toml"]
        for flag, value in options:
            argv.append(f"{flag}={value}")
        check(argv, work, lambda res: out.read_text())


# ---------------------------------------------------------------- rsm validate --runs

RUNS_COLUMNS = {"angle_deg": _plausible(0, 90), "pull_mm_s": _plausible(0, 10), "twist_rad_s": _plausible(0, 3.14),
                "force_N": _plausible(0, 30), "time_s": _plausible(0, 3)}


class _Reached(Exception):
    """Raised by the stand-in for the validation: the --runs table was accepted."""


def _accepting_validation(fidelity, angle_step, table6_limit, runs, sensitivity, params=None, progress=None,
                          verification=True):
    """Stands in for rsm.validation.solver.run_validation (which solves the real curves): checks that the
    table handed over is clean, then stops."""
    for name in ("angle_deg", "pull_mm_s", "twist_rad_s"):
        assert runs[name].dtype.kind == "f" and runs[name].map(math.isfinite).all(), name
    for name in ("force_N", "time_s"):
        assert runs[name].dtype.kind == "f", name
    raise _Reached


@_settings(40)
@given(data=csv_files(base=RUNS_COLUMNS))
def test_fuzz_validate_runs_csv(data):
    from unittest import mock
    with workdir() as work, mock.patch("rsm.validation.solver.run_validation", _accepting_validation):
        (work / "runs.csv").write_bytes(data)
        before = tree(work)
        with _time_limit(HANG_S):
            res = run_main(["validate", "--runs", work / "runs.csv", "-o", work / "out" / "v.json"])
        if isinstance(res.exception, _Reached):
            event("accepted")
            return
        event(f"exit {res.code}")
        problem = one_line_error(res, "validate")
        assert problem is None, problem
        assert not res.warnings, [str(w.message) for w in res.warnings]
        assert tree(work) == before


# ---------------------------------------------------------------- rsm run --population: population files

POP_PARAMS = st.sampled_from(["strength_N", "stiffness_N_mm", "viscosity_s", "stalk_strength_N", "nope", "",
                              "strength_N"])  # never sleep_s or the fault injectors: they are not apples
POP_KEYS = st.sampled_from(["mean", "sd", "low", "high", "value", "factor", "mu", "sigma", "edges", "weights", "of",
                            "base", "x"])
POP_DISTS = st.sampled_from(["normal", "truncnormal", "uniform", "lognormal", "histogram", "fixed", "scaled",
                             "normal", "uniform", "gamma", "", "Normal"])
TOML_NUMBERS = st.one_of(st.floats(min_value=-100, max_value=100, allow_nan=False).map(lambda v: f"{v:.3g}"),
                         st.sampled_from(["nan", "inf", "-inf", "1e999", "0", "-0", "1e308", "5e-324"]))
TOML_VALUES = st.one_of(TOML_NUMBERS, st.lists(TOML_NUMBERS, max_size=4).map(lambda v: "[" + ", ".join(v) + "]"),
                        st.sampled_from(['"strength_N"', '"x"', "true", '"1"', "[]", "{}", "x"]))


PLAUSIBLE_DISTS = {"normal": {"mean": (15, 30), "sd": (0.1, 5)}, "uniform": {"low": (10, 15), "high": (16, 30)},
                   "fixed": {"value": (10, 30)}, "lognormal": {"mean": (15, 30), "sd": (0.1, 5)},
                   "truncnormal": {"mean": (20, 25), "sd": (1, 3), "low": (10, 15), "high": (26, 30)}}


@st.composite
def population_files(draw):
    """Text of a population file: [params.NAME] tables, mostly a plausible distribution of a parameter
    the double has, at times hostile (unknown names, distributions and keys, any value), and at
    times a broken edit (truncation, trailing junk)."""
    lines = []
    names = draw(st.permutations(["strength_N", "stiffness_N_mm", "stalk_strength_N"]))
    for i in range(draw(st.integers(1, 3))):
        if draw(st.integers(0, 3)):   # plausible
            dist = draw(st.sampled_from(sorted(PLAUSIBLE_DISTS)))
            lines += [f"[params.{names[i]}]", f'dist = "{dist}"']
            lines += [f"{k} = {draw(st.floats(lo, hi)):.4g}" for k, (lo, hi) in PLAUSIBLE_DISTS[dist].items()]
        else:
            lines += [f"[params.{draw(POP_PARAMS) or 'x'}]", f'dist = "{draw(POP_DISTS)}"']
            lines += [f"{draw(POP_KEYS)} = {draw(TOML_VALUES)}" for _ in range(draw(st.integers(0, 4)))]
    text = "\n".join(lines) + "\n"
    edit = draw(st.integers(0, 9))
    if edit == 0:
        text = text[: draw(st.integers(0, len(text)))]
    elif edit == 1:
        text += draw(st.text(max_size=12))
    return text.encode()


def _population_output_ok(out: Path):
    def ok(res):
        header = out.read_text().splitlines()[0]
        assert "retention_rate" in header and out.with_name("r.apples.csv").exists()
    return ok


@_settings(15)
@given(pop=population_files(), samples=st.sampled_from(["2", "2", "3", "1", "0", "x"]),
       seed=st.sampled_from(["0"] * 4 + ["7", "-1"]))
def test_fuzz_run_population_files(pop, samples, seed):
    with workdir() as work:
        (work / "d.csv").write_text(DESIGN_HEADER + "1,30,5,0\n2,60,0,0\n")
        (work / "pop.toml").write_bytes(pop)
        out = work / "out" / "r.csv"
        check(["run", work / "d.csv", "-o", out, "--solver", FAKE, "--workers", "1", "--timeout-s", "10",
               "--population", work / "pop.toml", "--samples", samples, "--seed", seed], work,
              _population_output_ok(out), allowed=(0, 1, 2))


# ---------------------------------------------------------------- rsm augment: mutations of a diagnosis JSON

@pytest.fixture(scope="module")
def diagnosis_document(tmp_path_factory):
    """A real diagnosis JSON that stops on an ambiguous group (x1^2 x2, x2 x3^2, x2^3 on a CCD), the
    seed of every mutation, with the data it names."""
    import numpy as np
    from pydoe import ccdesign

    from rsm.diagnose.simulate import Scenario, draw_truth, make_dataset
    from rsm.factors import Factor, write_sidecar

    work = tmp_path_factory.mktemp("aug")
    factors = [Factor("x1", -1, 1), Factor("x2", -1, 1), Factor("x3", -1, 1)]
    sc = Scenario(ccdesign(3), tuple(factors), "a2b", 2.0)
    rng = np.random.default_rng(5)
    make_dataset(sc, draw_truth(sc, rng), rng).to_csv(work / "data.csv", index=False)
    write_sidecar(work / "data.csv", factors)
    res = run_main(["diagnose", work / "data.csv", "--factors", "x1,x2,x3", "--response", "y", "--order-column",
                    "run", "--json", work / "diag.json"])
    assert res.code == 0, res.err
    return json.loads((work / "diag.json").read_text()), work / "data.csv"


@st.composite
def mutated_documents(draw, doc):
    """``doc`` with values anywhere mutated, at times truncated."""
    text = json.dumps(_mutate_values(draw, doc, used_only=False))
    if draw(st.integers(0, 9)) == 0:
        text = text[: draw(st.integers(0, len(text)))]
    return text.encode()


@_settings(30)
@given(data=st.data(), runs=st.sampled_from(["2"] * 6 + ["1", "0", "x"]),
       group=st.sampled_from(["1"] * 6 + ["2", "0"]),
       constraint=st.sampled_from([None] * 6 + ["x1 + x2 <= 0.5", "x1 + x9 <= 1", "x1 >= 5"]))
def test_fuzz_augment_on_mutated_diagnosis_json(diagnosis_document, data, runs, group, constraint):
    doc, data_csv = diagnosis_document
    blob = data.draw(mutated_documents(doc))
    with workdir() as work:
        (work / "diag.json").write_bytes(blob)
        out = work / "out" / "next.csv"
        argv = ["augment", work / "diag.json", "--data", data_csv, "--runs", runs, "--group", group, "-o", out,
                "--starts", "1", "--candidate-levels", "3"] + (["--constraint", constraint] if constraint else [])
        check(argv, work, lambda res: out.read_text().splitlines()[0] == "run,x1,x2,x3")


# ---------------------------------------------------------------- rsm calibrate: measurement files

MEASUREMENT_COLUMNS = {
    "source": st.just("lab"), "group": st.sampled_from(["a", "b", "c"]),
    "setup": st.sampled_from([""] * 8 + ["tensile_machine", "chuck"]),
    "angle_deg": _plausible(0, 90), "pull_mm_s": _plausible(0, 10), "twist_rad_s": _plausible(0, 3.14),
    "quantity": st.sampled_from(["force_N"] * 8 + ["time_s", "failure_displacement_mm"]),
    "value": _plausible(0.1, 40), "sd": st.sampled_from([""] * 8 + ["0.5"]), "n": st.sampled_from([""] * 8 + ["3"])}


def _accepting_loop(data, predictor, candidates, base=None, settings=None):
    """Stands in for rsm.calibrate.loop.calibrate (which solves): checks the data handed over, then stops."""
    for row in data.rows:
        assert math.isfinite(row.value) and (row.sd is None or row.sd >= 0), row
        c = row.condition
        assert all(v is None or math.isfinite(v) for v in (c.angle_deg, c.pull_mm_s, c.twist_rad_s)), row
    raise _Reached


@_settings(30)
@given(data=csv_files(base=MEASUREMENT_COLUMNS), noise=st.sampled_from(["0.05"] * 6 + [None, "0", "-1", "nan"]),
       effects=st.sampled_from(["layer_area"] * 6 + ["layer_area,fruit_weight", "auto", "nope", ",",
                                                      "layer_area,layer_area"]))
def test_fuzz_calibrate_measurement_files_before_any_solve(data, noise, effects):
    from unittest import mock
    with workdir() as work, mock.patch("rsm.calibrate.loop.calibrate", _accepting_loop):
        (work / "m.csv").write_bytes(data)
        before = tree(work)
        argv = ["calibrate", work / "m.csv", "--effects", effects, "--store", work / "out" / "s.sqlite",
                "--json", work / "out" / "c.json"] + (["--relative-noise", noise] if noise else [])
        with _time_limit(HANG_S):
            res = run_main(argv)
        if isinstance(res.exception, _Reached):
            event("accepted")
            return
        event(f"exit {res.code}: " + re.sub(r"'[^']*'|\S*/\S*|[-+.\de]+", "_", (res.err_lines or [""])[-1])[:60])
        assert res.exception is None, (type(res.exception).__name__, str(res.exception)[:300])
        assert res.code == 2 and "Traceback" not in res.err, res.err[-500:]
        if not res.err.startswith("usage: rsm"):
            problem = one_line_error(res, "calibrate")
            assert problem is None, problem
        assert not res.warnings, [str(w.message) for w in res.warnings]
        assert tree(work) == before
