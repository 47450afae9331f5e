"""Block labels as a CSV holds them, and the label of a new block of runs (``rsm design
--augment`` and ``rsm augment`` both add runs as a block of their own)."""
from __future__ import annotations

import numpy as np

from ..errors import RsmInputError


def block_label(value):
    """A block label as written: whole numbers as int (1, not 1.0), anything else as text."""
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)) and float(value).is_integer():
        return int(value)
    return str(value)


def new_block_label(existing, requested, holder: str = "the existing design"):
    """The label of the new runs' block: ``requested`` (a number if it reads as a whole number),
    else the next whole number after the existing ones, else ``augment``."""
    if requested is not None:
        text = str(requested).strip()
        if not text:
            raise RsmInputError("--new-block needs a label")
        label = int(text) if text.lstrip("-").isdigit() else text
        if str(label) in {str(v) for v in existing}:  # 1 and '1' are the same block in a CSV
            raise RsmInputError(f"--new-block {text}: {holder} already has a block {text}")
        return label
    numbers = [v for v in existing if isinstance(v, int)]
    if existing and len(numbers) == len(existing):
        return max(numbers) + 1
    if "augment" in existing:
        raise RsmInputError(f"{holder} has a block 'augment'; name the new one with --new-block LABEL")
    return "augment"
