"""argparse ``type=`` parsers for bounded numbers, shared by the commands: a value that does not
parse or is out of range is argparse's usage line plus one error naming the value."""
from __future__ import annotations

import argparse
import re


def number(accept, requirement: str):
    """A float for which ``accept(value)`` holds; else "'TEXT' must REQUIREMENT"."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not accept(value):
            raise argparse.ArgumentTypeError(f"{text!r} must {requirement}")
        return value
    return parse


def whole(minimum: int, requirement: str | None = None, maximum: int | None = None, why: str = ""):
    """An int of at least ``minimum`` (and at most ``maximum``); else "'TEXT' must be at least
    MINIMUM" (or REQUIREMENT), or "'TEXT' must be at most MAXIMUM (WHY)"."""
    requirement = requirement or f"be at least {minimum}"

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{text!r} must {requirement}")
        if maximum is not None and value > maximum:
            raise argparse.ArgumentTypeError(f"{text!r} must be at most {maximum:,}" + (f" ({why})" if why else ""))
        return value
    return parse


_FILE_STEM = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")


def file_stem(text: str) -> str:
    """A base name for files inside ``--report-dir``: letters, digits, ``.``, ``_`` and ``-``, not
    starting with a dot, so that it cannot name a folder, climb out (``../x``) or hide the file."""
    if not _FILE_STEM.fullmatch(text):
        raise argparse.ArgumentTypeError(f"{text!r} must be a plain file name (letters, digits, '.', '_', '-'; "
                                         f"not starting with '.' or '-')")
    return text
