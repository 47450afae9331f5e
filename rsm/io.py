"""Every file a command reads or writes goes through here, so that every problem with it is one line.

Reading: ``read_text``, ``read_json`` and ``read_csv_table`` report a folder, a missing file,
a file that cannot be read, bad encoding, bad JSON, excessive nesting and repeated column
names as one ``RsmInputError`` naming the file. Writing: ``ensure_writable`` checks an output
path *without creating anything* (so a command that then rejects its input leaves no folder
behind), and ``write_text_atomic`` creates the folders and replaces the file in one rename, so
a failed command leaves no partial file.
"""
from __future__ import annotations

import csv
import io
import json
import os
import re
import tempfile
from pathlib import Path

from .errors import RsmInputError

# JSON nested deeper than this is refused before parsing: the files we read are at most about six
# levels deep, and Python's parser recurses (a few thousand levels raise RecursionError).
MAX_JSON_DEPTH = 64
# A text file larger than this is not one of ours (a 100,000-run results CSV is about 10 MB).
MAX_INPUT_BYTES = 256 * 1024 * 1024
# An error quotes at most this much of a cell.
MAX_QUOTED_CHARS = 60


def _describe(what: str, path: Path) -> str:
    return f"{what} {path}" if what else str(path)


def check_readable_file(path: str | Path, what: str = "") -> Path:
    """The path as a Path when it names a readable regular file; one-line RsmInputError otherwise."""
    path = Path(path)
    name = _describe(what, path)
    try:
        if path.is_dir():
            raise RsmInputError(f"{name} is a folder, not a file")
        if not path.exists():
            raise RsmInputError(f"{name} does not exist")
        if not path.is_file():
            raise RsmInputError(f"{name} is not a regular file")
        size = path.stat().st_size
    except OSError as exc:
        raise RsmInputError(f"cannot read {name}: {exc.strerror or exc}") from None
    if size > MAX_INPUT_BYTES:
        raise RsmInputError(f"{name} is {size / 2**20:.0f} MiB; inputs larger than "
                            f"{MAX_INPUT_BYTES // 2**20} MiB are refused")
    return path


def read_text(path: str | Path, what: str = "", encoding: str = "utf-8-sig") -> str:
    """The file's text (UTF-8; a byte-order mark is dropped)."""
    path = check_readable_file(path, what)
    name = _describe(what, path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise RsmInputError(f"cannot read {name}: {exc.strerror or exc}") from None
    try:
        text = data.decode(encoding)
    except UnicodeDecodeError as exc:
        raise RsmInputError(f"{name} is not UTF-8 text (byte {exc.start + 1} is 0x{data[exc.start]:02x}); "
                            f"save it as UTF-8") from None
    if "\x00" in text:
        raise RsmInputError(f"{name} is not a text file (it contains NUL bytes)")
    # universal newlines, as Python's text mode reads them: a spreadsheet's "CSV (Macintosh)"
    # ends its lines with a bare CR, which the csv module would take for a cell's content
    return text.replace("\r\n", "\n").replace("\r", "\n")


_JSON_STRING = re.compile(r'"(?:[^"\\]|\\.)*"', re.S)
_JSON_BRACKET = re.compile(r"[\[\]{}]")


def json_depth(text: str) -> int:
    """Deepest nesting of arrays and objects in a JSON text (brackets inside strings ignored)."""
    depth = deepest = 0
    for m in _JSON_BRACKET.finditer(_JSON_STRING.sub('""', text)):
        if m.group() in "[{":
            depth += 1
            deepest = max(deepest, depth)
        else:
            depth -= 1
    return deepest


def parse_json(text: str, name: str, max_depth: int = MAX_JSON_DEPTH):
    """Parse JSON text; ``name`` says where it came from in the one-line error."""
    depth = json_depth(text)
    if depth > max_depth:
        raise RsmInputError(f"{name} nests {depth} levels deep; at most {max_depth} are accepted")
    try:
        return json.loads(text)
    except RecursionError:  # the depth check makes this unreachable; kept as a second fence
        raise RsmInputError(f"{name} nests too deep to read") from None
    except ValueError as exc:
        raise RsmInputError(f"{name} is not valid JSON: {str(exc).splitlines()[0]}") from None


def read_json(path: str | Path, what: str = "", max_depth: int = MAX_JSON_DEPTH):
    """The parsed JSON of a file."""
    path = Path(path)
    return parse_json(read_text(path, what), _describe(what, path), max_depth)


def recorded_command(data) -> str | None:
    """The rsm command ('fit', 'diagnose', ...) whose output a parsed JSON document says it is: its
    provenance ``command`` (the command line as a list, or its text) starts with rsm; else None."""
    cmd = data.get("command") if isinstance(data, dict) else None
    if isinstance(cmd, str):
        cmd = cmd.split()
    if not isinstance(cmd, list) or len(cmd) < 2 or not all(isinstance(c, str) for c in cmd[:2]):
        return None
    return cmd[1] if Path(cmd[0]).name == "rsm" else None


def _nonblank_rows(text: str, name: str):
    """The non-blank rows of the CSV ``text``, one at a time; the csv module's own errors (a
    cell over its field limit, a stray quote) become one line naming ``name``."""
    reader = csv.reader(io.StringIO(text))
    try:
        for row in reader:
            if any(c.strip() for c in row):
                yield row
    except csv.Error as exc:
        raise RsmInputError(f"{name} is not a readable CSV (line {reader.line_num}: {exc})") from None


def csv_rows(text: str, name: str) -> list[list[str]]:
    """The non-blank rows of the CSV ``text``; ``name`` says where it came from in an error."""
    return list(_nonblank_rows(text, name))


def header_cells(text: str, name: str = "the CSV text") -> list[str]:
    """The first non-blank CSV row of ``text``, cells stripped (pandas would rename a repeated name)."""
    for row in _nonblank_rows(text, name):
        return [c.strip() for c in row]
    return []


def check_unique_columns(columns, name: str, what: str = "column name") -> None:
    """One-line error when a name appears twice (pandas would silently rename the second ``x.1``)."""
    seen, repeated = set(), []
    for c in columns:
        if c in seen and c not in repeated:
            repeated.append(c)
        seen.add(c)
    if repeated:
        raise RsmInputError(f"{name} repeats the {what}{'s' if len(repeated) > 1 else ''} "
                            f"{', '.join(repr(c) for c in repeated)}")


def read_csv_table(path: str | Path, what: str = "data file", allow_no_rows: bool = False):
    """A CSV file as a pandas DataFrame.

    Only an empty cell is missing (NaN); ``n/a``, ``NA`` and the like stay text, so an error
    can quote the cell as written. Repeated column names, a file without a header, and (unless
    ``allow_no_rows``) a header without rows are one-line errors."""
    import pandas as pd

    path = Path(path)
    name = _describe(what, path)
    text = read_text(path, what)
    if not text.strip():
        raise RsmInputError(f"{name} is empty")
    check_unique_columns(header_cells(text, name), name)
    try:
        df = pd.read_csv(io.StringIO(text), keep_default_na=False, na_values=[""], skip_blank_lines=True)
    except pd.errors.EmptyDataError:
        raise RsmInputError(f"{name} is empty") from None
    except (pd.errors.ParserError, ValueError, OverflowError) as exc:
        raise RsmInputError(f"{name} is not a readable CSV: {str(exc).strip().splitlines()[0]}") from None
    if not df.index.equals(pd.RangeIndex(len(df))):
        # rows with more cells than the header: pandas silently makes the first cells an index
        raise RsmInputError(f"{name}: {_longer_row(text)} has more cells than the header has columns "
                            f"({len(header_cells(text, name))})")
    columns = [str(c).strip() for c in df.columns]
    blank = [i + 1 for i, c in enumerate(columns) if not c or c.startswith("Unnamed: ")]
    if blank:
        raise RsmInputError(f"{name}: column {blank[0]} has no name")
    check_unique_columns(columns, name)
    df.columns = columns
    if df.empty and not allow_no_rows:
        raise RsmInputError(f"{name} has a header but no rows")
    return df


def _longer_row(text: str) -> str:
    """'line N' of the first row with more cells than the header (or 'a row')."""
    rows = csv.reader(io.StringIO(text))
    width = None
    for row in rows:
        if width is None:
            if any(c.strip() for c in row):
                width = len(row)
        elif len(row) > width:
            return f"line {rows.line_num}"
    return "a row"


def cell_text(value) -> str:
    """A cell as the user wrote it, for an error message: ``'n/a'``, ``'inf'``, ``an empty cell``."""
    if value is None:
        return "an empty cell"
    if isinstance(value, str):
        if len(value) > MAX_QUOTED_CHARS:  # an error stays a readable line, whatever the cell holds
            return repr(value[:MAX_QUOTED_CHARS]) + f"... ({len(value):,} characters)"
        return repr(value)
    try:
        number = float(value)
    except (TypeError, ValueError):
        return repr(str(value))
    if number != number:
        return "an empty cell"
    return repr(f"{number:g}" if number in (float("inf"), float("-inf")) else str(value))


# ---------------------------------------------------------------- writing

def ensure_writable(path: str | Path) -> Path:
    """Fail early, with one line, when ``path`` cannot be written. Creates nothing: the folders
    a path needs are made by the write itself (``write_text_atomic``, ``make_parent``)."""
    path = Path(path)
    try:
        return _check_writable(path)
    except OSError as exc:  # a name too long, a loop of links: the path itself cannot be looked up
        raise RsmInputError(f"cannot write {path}: {exc.strerror or exc}") from None


def _check_writable(path: Path) -> Path:
    if path.is_dir():
        raise RsmInputError(f"cannot write {path}: it is a folder")
    parent = path.parent if str(path.parent) else Path(".")
    existing = parent
    while not existing.exists():
        if existing.parent == existing:
            break
        existing = existing.parent
    if not existing.is_dir():
        raise RsmInputError(f"cannot create folder {parent}: {existing} is a file")
    # os.access says yes to root everywhere, so probe by creating a file where the output will go
    try:
        fd, probe = tempfile.mkstemp(dir=existing, prefix=f".{path.name}.", suffix=".probe")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        what = path if existing == parent else f"folder {parent}"
        raise RsmInputError(f"cannot write {what}: {exc.strerror or exc}") from None
    if path.exists() and not os.access(path, os.W_OK):
        raise RsmInputError(f"cannot write {path}: permission denied")
    return path


def make_parent(path: str | Path) -> Path:
    """Create the folders ``path`` needs (after every input has been checked)."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RsmInputError(f"cannot create folder {path.parent}: {exc.strerror or exc}") from None
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text_atomic(path: str | Path, text: str) -> Path:
    path = ensure_writable(path)
    make_parent(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; outputs get the usual permissions
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def write_json_atomic(path: str | Path, data) -> Path:
    return write_text_atomic(path, json.dumps(data, indent=2, allow_nan=False) + "\n")
