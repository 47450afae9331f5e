"""Shared by the hostile-input regression tests and the fuzz harness: run a command through the CLI's
entry function in-process, and fingerprint a folder so that "no file created or changed" can be checked."""
from __future__ import annotations

import contextlib
import hashlib
import io
import os
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

from rsm.cli import main


@dataclass
class Outcome:
    code: int | None          # exit status (None when an exception escaped main)
    out: str
    err: str
    exception: BaseException | None
    warnings: list
    seconds: float

    @property
    def err_lines(self) -> list[str]:
        return self.err.strip().splitlines()


def run_main(argv: list[str]) -> Outcome:
    """``rsm ARGV`` in this process: exit status, stdout, stderr and any escaped exception."""
    out, err = io.StringIO(), io.StringIO()
    exc = None
    code = None
    started = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught, contextlib.redirect_stdout(out), \
            contextlib.redirect_stderr(err):
        warnings.simplefilter("always")
        try:
            code = main([str(a) for a in argv])
        except SystemExit as stop:  # argparse's own errors: usage + error, exit 2
            code = stop.code if isinstance(stop.code, int) else 2
        except BaseException as e:  # noqa: BLE001 - an escaped exception is what we look for
            exc = e
    return Outcome(code, out.getvalue(), err.getvalue(), exc, list(caught), time.perf_counter() - started)


def tree(root: Path) -> dict[str, str]:
    """Every file and folder under ``root``: relative path -> sha256 of the bytes (``dir`` for a folder)."""
    root = Path(root)
    found = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for d in dirnames:
            found[os.path.relpath(os.path.join(dirpath, d), root)] = "dir"
        for f in filenames:
            path = os.path.join(dirpath, f)
            rel = os.path.relpath(path, root)
            if os.path.islink(path) or not os.path.isfile(path):
                found[rel] = "special"
                continue
            with open(path, "rb") as fh:
                found[rel] = hashlib.sha256(fh.read()).hexdigest()
    return found


def one_line_error(outcome: Outcome, command: str) -> str | None:
    """None when ``outcome`` is exit 2 with exactly one stderr line ``rsm COMMAND: error: ...`` and no
    traceback; otherwise what is wrong with it."""
    if outcome.exception is not None:
        return f"exception escaped: {type(outcome.exception).__name__}: {outcome.exception}"[:500]
    if outcome.code != 2:
        return f"exit {outcome.code}, not 2 (stderr: {outcome.err[-300:]!r})"
    lines = outcome.err_lines
    if "Traceback" in outcome.err:
        return "a traceback on stderr"
    if len(lines) != 1:
        return f"{len(lines)} lines on stderr: {outcome.err[:500]!r}"
    if not lines[0].startswith(f"rsm {command}: error: "):
        return f"stderr is not one of ours: {lines[0][:300]!r}"
    return None
