"""File helpers for the CLI. The helpers themselves live in ``rsm.io`` (library code uses them
too, and must not import rsm.cli); this module re-exports them and adds the provenance helper."""
from __future__ import annotations

from ..io import (check_readable_file, ensure_writable, make_parent, read_csv_table, read_json,  # noqa: F401
                  read_text, write_json_atomic, write_text_atomic)


def command_line(args) -> list[str]:
    """The command line that produced ``args`` (``["rsm", "fit", ...]``), for provenance."""
    return list(getattr(args, "_argv", ["rsm"]))
