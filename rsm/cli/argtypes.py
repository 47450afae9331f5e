"""argparse ``type=`` parsers for bounded numbers, shared by the commands: a value that does not
parse or is out of range is argparse's usage line plus one error naming the value."""
from __future__ import annotations

import argparse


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


def whole(minimum: int, requirement: str | None = None):
    """An int of at least ``minimum``; else "'TEXT' must be at least MINIMUM" (or REQUIREMENT)."""
    requirement = requirement or f"be at least {minimum}"

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{text!r} must {requirement}")
        return value
    return parse
