"""The ``rsm`` command line: one entry point that discovers its subcommands.

Each module in ``rsm.cli.commands`` is one subcommand and declares ``NAME``, ``HELP``,
``add_arguments(parser)`` and ``run(args) -> int``, and ``files(args) -> (inputs, outputs)`` when
it reads or writes files (checked before ``run``: see ``common.check_distinct_files``). Adding a
command is adding a file.
The CLI only parses arguments and reads and writes files; the work is in the Python API.
"""
from __future__ import annotations

import argparse
import errno
import sys

from ..errors import ExtensionError, RsmInputError
from ..registry import discover, is_text, need
from . import commands


_COMMAND_NEEDS = (need("NAME", is_text, "NAME (the command's name, text)"), need("HELP", is_text, "HELP (text)"),
                  need("add_arguments", callable, "add_arguments(parser)"), need("run", callable, "run(args) -> int"))


def _discover():
    """Every command module, in name order; one lacking what a command needs is refused in one line."""
    return discover(commands, "command", _COMMAND_NEEDS, key="NAME")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rsm", description="Design of experiments and response surfaces around an FE surrogate solver.",
        allow_abbrev=False)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for module in _discover():
        # no abbreviations: a mistyped --setup must not become --setups (or --param become --params)
        p = sub.add_parser(module.NAME, help=module.HELP, description=getattr(module, "DESCRIPTION", module.HELP),
                           allow_abbrev=False)
        module.add_arguments(p)
        p.set_defaults(_run=module.run, _files=getattr(module, "files", None), _parser=p)
    return parser


def _input_error_types():
    types = [RsmInputError]
    try:  # the solver has its own input-error type; the CLI reports both the same way
        from solver import SolverInputError
        types.append(SolverInputError)
    except ImportError:
        pass
    return tuple(types)


def one_line(text: str) -> str:
    """``text`` with every character that could start a new line or move the cursor (a newline or
    carriage return quoted from a file, a form feed, U+2028, ...) written as an escape, so that an
    error stays one line whatever the input contained."""
    import unicodedata

    out = []
    for ch in text:
        if unicodedata.category(ch) in ("Cc", "Zl", "Zp"):
            out.append(ch.encode("unicode_escape").decode("ascii"))
        else:
            out.append(ch)
    return "".join(out)


MAX_ERROR_CHARS = 2000
_BAD_PATH_ERRNOS = (errno.ENAMETOOLONG, errno.ELOOP)


def _shortened(text: str) -> str:
    """An error longer than a few lines of a terminal (a name quoted from a huge cell) is cut."""
    if len(text) <= MAX_ERROR_CHARS:
        return text
    return f"{text[:MAX_ERROR_CHARS]}... ({len(text):,} characters in all)"


def main(argv: list[str] | None = None) -> int:
    try:
        parser = build_parser()
    except ExtensionError as exc:  # a broken extension module: one line naming its file, for every command
        print(f"rsm: error: {_shortened(one_line(str(exc)))}", file=sys.stderr)
        return 2
    argv = list(sys.argv[1:] if argv is None else argv)
    args, unknown = parser.parse_known_args(argv)
    if unknown:  # told by the command's own parser, so the usage shown is the command's (exit 2)
        args._parser.error(f"unrecognized arguments: {' '.join(unknown)}")
    args._argv = ["rsm", *argv]  # the command line, for provenance in JSON outputs
    try:
        if args._files is not None:
            from .common import check_distinct_files
            check_distinct_files(*args._files(args))
        code = int(args._run(args) or 0)
        sys.stdout.flush()  # here, so that a reader that went away is seen below, not at exit
        return code
    except _input_error_types() as exc:
        print(f"rsm {args.command}: error: {_shortened(one_line(str(exc)))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"rsm {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return _stdout_closed()
    except OSError as exc:  # after BrokenPipeError, which is one
        if exc.errno not in _BAD_PATH_ERRNOS:
            raise
        # a path the system cannot even look up is bad input, wherever the command first touched it
        print(f"rsm {args.command}: error: {_shortened(one_line(f'{exc.filename}: {exc.strerror}'))}",
              file=sys.stderr)
        return 2


def _stdout_closed() -> int:
    """The reader of stdout went away (``rsm diagnose ... | head``): end quietly, as a command killed
    by SIGPIPE would, with its status 128 + 13; the files already written stay."""
    import os
    import signal

    try:  # what is still buffered for stdout goes nowhere, so the flush at exit cannot fail again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError):  # stdout is not a file (e.g. captured in-process)
        pass
    return 128 + signal.SIGPIPE


if __name__ == "__main__":
    sys.exit(main())
