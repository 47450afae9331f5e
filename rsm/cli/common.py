"""The conventions every ``rsm`` command shares, written once.

- ``--json PATH``: the command's machine-readable output as JSON, to PATH, or to stdout with
  ``-`` (then nothing else is printed on stdout). Every command has it, with this one meaning.
- ``-o/--output PATH``: the command's main output file; ``--report-dir DIR``: its Markdown
  tables and figures; ``--force``: replace an existing output that is not one this command wrote
  earlier (which a rerun replaces without asking; a JSON document is recognised by its
  provenance). ``rsm design`` and ``rsm augment`` refuse any existing -o without ``--force``.
- Provenance: every JSON document says which command line and which rsm version wrote it.
- Progress: a bar on stderr for long work, only when stderr is a terminal.
- Every output path is checked before any work, so a rejected command leaves nothing behind;
  a command's ``files(args)`` names its inputs and outputs, and ``rsm.cli.main`` refuses an
  output that is an input or another output (``check_distinct_files``).
"""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Callable

from .. import __version__
from ..errors import RsmInputError
from ..io import ensure_writable, write_json_atomic

STDOUT = "-"   # --json -: the JSON goes to stdout


# ---------------------------------------------------------------- the shared options

def add_json_option(parser, what: str = "a summary") -> None:
    parser.add_argument("--json", metavar="PATH", help=f"write {what} as JSON to PATH ('-' for stdout)")


def add_output_option(parser, help: str, *, required: bool = False, default=None, metavar: str = "PATH") -> None:
    parser.add_argument("-o", "--output", required=required, default=default, metavar=metavar, help=help)


def add_report_dir_option(parser, what: str) -> None:
    parser.add_argument("--report-dir", metavar="DIR", help=f"write {what} into DIR")


def add_force_option(parser, what: str = "an existing output file") -> None:
    parser.add_argument("--force", action="store_true", help=f"replace {what}")


def add_data_options(parser, data: str, response: str, range_default: str) -> None:
    """DATA.csv, ``--factors``, ``--response`` (repeatable) and ``--range`` of the commands that
    model a data file (fit, diagnose)."""
    parser.add_argument("data", help=data)
    parser.add_argument("--factors", help="comma-separated factor columns, e.g. angle_deg,pull_mm_s (default: the "
                        "factors of DATA's NAME.factors.json sidecar, which rsm design writes and rsm run copies)")
    parser.add_argument("--response", action="append", required=True,
                        help=f"{response}; comma-separated names are several, as in --factors")
    parser.add_argument("--range", action="append", default=[], metavar="NAME=LOW:HIGH",
                        help=f"coding range of a factor (repeatable; default {range_default})")


def factor_names(args) -> list[str]:
    """The ``--factors`` list: at least one name, none twice; without ``--factors``, the factors of
    the data's sidecar (a design's NAME.factors.json, which rsm run copies beside its results)."""
    if args.factors is None:
        from ..factors import read_sidecar, sidecar_path

        found = read_sidecar(args.data)
        if not found:
            raise RsmInputError(f"give --factors: {args.data} has no factor sidecar {sidecar_path(args.data).name} "
                                "to take them from")
        return [f.name for f in found]
    names = [n.strip() for n in args.factors.split(",")]
    if not any(names):
        raise RsmInputError("--factors needs at least one column name")
    if not all(names):  # "a,,b" or a trailing comma: a name left out by a slip
        raise RsmInputError(f"--factors has an empty name: {args.factors!r}")
    if len(set(names)) != len(names):
        raise RsmInputError(f"--factors repeats a name: {args.factors}")
    return names


def response_names(args) -> list[str]:
    """The ``--response`` values, each split at commas like ``--factors`` (``force_N,time_s`` is two
    responses), in order, a name given twice kept once; an empty name is refused."""
    names = []
    for text in args.response:
        parts = [n.strip() for n in text.split(",")]
        if not all(parts):
            raise RsmInputError(f"--response has an empty name: {text!r}")
        names.extend(parts)
    return list(dict.fromkeys(names))


def factor_ranges(args) -> dict:
    """The ``--range`` options by factor name, each parsed; a factor given two ranges is refused
    (the later one used to win silently)."""
    from ..factors import parse_range

    ranges = {}
    for spec in args.range:
        r = parse_range(spec)
        if r.name in ranges:
            raise RsmInputError(f"--range gives {r.name} twice")
        ranges[r.name] = r
    return ranges


# ---------------------------------------------------------------- --json

def json_to_stdout(args) -> bool:
    """True when ``--json -``: stdout holds the JSON and nothing else."""
    return getattr(args, "json", None) == STDOUT


def json_path(args) -> Path | None:
    """The ``--json`` file, checked now (before any work): writable, and if it exists, an earlier
    output of this command or ``--force`` given. None for no ``--json`` or stdout."""
    value = getattr(args, "json", None)
    if value in (None, STDOUT):
        return None
    command = getattr(args, "command", None)
    return check_overwrite(value, getattr(args, "force", False), lambda p: written_by(p, command),
                           f"an earlier rsm {command} output" if command else "")


def write_json_output(args, data) -> Path | None:
    """Write ``data`` where ``--json`` says: a file (atomically; returned) or stdout."""
    if json_to_stdout(args):
        sys.stdout.write(json.dumps(data, indent=2, allow_nan=False) + "\n")
        return None
    path = json_path(args)
    if path is not None:
        try:
            write_json_atomic(path, data)
        except OSError as exc:
            raise RsmInputError(f"cannot write {path}: {exc.strerror or exc}") from None
    return path


def say(args, text: str) -> None:
    """A line for the reader on stdout, unless stdout holds the JSON."""
    if not json_to_stdout(args):
        print(text)


# ---------------------------------------------------------------- provenance

def command_line(args) -> list[str]:
    """The command line that produced ``args`` (``["rsm", "fit", ...]``)."""
    return list(getattr(args, "_argv", ["rsm"]))


def provenance(args) -> dict:
    """What every JSON document records about who wrote it."""
    return {"command": command_line(args), "rsm_version": __version__}


# ---------------------------------------------------------------- overwriting

def check_overwrite(path, force: bool, earlier_output: Callable[[Path], bool] | None = None,
                    what: str = "") -> Path:
    """``path`` checked writable; an existing file is refused unless ``force`` or it is an output
    this command wrote earlier (``earlier_output(path)``, e.g. a rerun's). One-line RsmInputError."""
    path = ensure_writable(path)
    if path.exists() and not force and not (earlier_output is not None and earlier_output(path)):
        kind = f" and is not {what}" if what else ""
        raise RsmInputError(f"{path} exists{kind}; pass --force to replace it")
    return path


def check_design_output(path, force: bool, option: str) -> Path:
    """A design CSV another command writes (``option``, e.g. "--next-design") and its factor sidecar:
    the name ends in .csv, and an existing file is replaced only with ``force``, as rsm design
    replaces a design. One-line RsmInputError."""
    from ..factors import sidecar_path
    if not str(path).lower().endswith(".csv"):
        raise RsmInputError(f"{option} {path} must end in .csv")
    checked = check_overwrite(path, force)
    check_overwrite(sidecar_path(path), force)
    return checked


def check_distinct_files(inputs: dict, outputs: dict) -> None:
    """Before any work: no output of a command is one of its inputs (not even with ``--force``: an
    input is never overwritten), no two outputs name the same file (the second would replace the
    first), and only ``--json`` takes ``-`` for stdout. ``inputs`` and ``outputs`` map the option as
    the user writes it (``-o``, ``--json``, ``DATA``) to its path, or None when not given."""
    def same(value):
        path = os.path.realpath(os.fspath(value))   # a symbolic link or ./x is the file it names
        try:
            found = os.stat(path)
        except OSError:
            return path
        return found.st_dev, found.st_ino           # and a hard link is the same file too

    given_inputs = {same(v): label for label, v in inputs.items() if v is not None and v != STDOUT}
    taken: dict[str, str] = {}
    for label, value in outputs.items():
        if value is None or (value == STDOUT and label == "--json"):
            continue
        if value == STDOUT:
            raise RsmInputError(f"{label} -: only --json writes to stdout ('-'); give {label} a file path")
        key = same(value)
        if key in given_inputs:
            raise RsmInputError(f"{label} {value} must differ from {given_inputs[key]}: an input is never overwritten")
        if key in taken:
            raise RsmInputError(f"{taken[key]} and {label} name the same file {value}; give each output its own path")
        taken[key] = label


def starts_with(first_line: str) -> Callable[[Path], bool]:
    """A test for ``check_overwrite``: the file's first line starts with ``first_line`` (how a
    Markdown, CSV or TOML output of ours is told from a user's file of the same name)."""
    def earlier(path: Path) -> bool:
        try:
            with Path(path).open(encoding="utf-8") as fh:
                return fh.readline().startswith(first_line)
        except (OSError, UnicodeDecodeError):
            return False
    return earlier


def _release(version: str) -> tuple[int, ...] | None:
    """'0.1.0' -> (0, 1, 0); None for text that is not a plain dotted release number."""
    parts = version.split(".")
    return tuple(int(p) for p in parts) if all(p.isdigit() for p in parts) else None


def warn_if_newer(data, path, command: str) -> None:
    """One warning line on stderr when a JSON input records an rsm newer than this one: it is read as
    this version understands it, which may not be what its fields mean."""
    version = data.get("rsm_version") if isinstance(data, dict) else None
    theirs, ours = (_release(version) if isinstance(version, str) else None), _release(__version__)
    if theirs is not None and ours is not None and theirs > ours:
        print(f"rsm {command}: warning: {path} was written by rsm {version}, newer than this rsm {__version__}; "
              f"it is read as this version understands it", file=sys.stderr)


def written_by(path: Path, *commands: str) -> bool:
    """True when ``path`` is a JSON document whose provenance names ``rsm COMMAND``."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return False
    command = data.get("command") if isinstance(data, dict) else None
    return isinstance(command, list) and command[:1] == ["rsm"] and command[1:2] in ([c] for c in commands)


# ---------------------------------------------------------------- progress

class ProgressBar:
    """A tqdm bar on stderr when stderr is a terminal, else nothing; a context manager.

    ``update(n)`` and ``grow(n)`` (more work found) do nothing without a bar, so the work's code
    needs no test of its own."""

    def __init__(self, desc: str, unit: str, total: int | None = None, **options):
        self.bar = None
        if sys.stderr.isatty():
            from tqdm import tqdm
            self.bar = tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, dynamic_ncols=True, **options)

    def update(self, n: int = 1) -> None:
        if self.bar is not None:
            self.bar.update(n)

    def grow(self, n: int) -> None:
        if self.bar is not None:
            self.bar.total = (self.bar.total or 0) + n
            self.bar.refresh()

    def postfix(self, counts: dict) -> None:
        if self.bar is not None:
            self.bar.set_postfix(counts, refresh=False)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class CampaignProgress(ProgressBar):
    """rsm.runs' progress protocol (start, reuse, finish, close) on one bar that spans every
    campaign of a command: runs done, failed and reused. The bar ends with the ``with`` block."""

    def __init__(self, desc: str, unit: str = "run", done: str = "done"):
        super().__init__(desc, unit)
        self._done = done
        self.counts = {done: 0, "failed": 0, "reused": 0}

    def start(self, total: int, reused: int) -> None:
        self.counts["reused"] += reused
        self.grow(total)
        self._show(reused)

    def reuse(self, n: int) -> None:
        self.counts["reused"] += n
        self._show(n)

    def finish(self, status: str) -> None:
        self.counts["failed" if status in ("failed", "timeout") else self._done] += 1
        self._show(1)

    def _show(self, n: int) -> None:
        self.postfix(self.counts)
        self.update(n)

    def close(self) -> None:
        """The end of one campaign: the bar goes on (it closes with the ``with`` block)."""

    def __exit__(self, *exc):
        ProgressBar.close(self)
