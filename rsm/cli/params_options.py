"""The options every solving command shares for its solver parameters: --params, --setup, --setups.

Precedence, lowest first: the solver's defaults (solver/params.toml), --params FILE.toml,
--setup NAME (from --setups FILE.toml, default the shipped rsm/data/bao2024/bao2024_setups.toml),
then --param KEY=VALUE. The commands hash the full parameter set into their run keys, so a run
with other parameters never reuses a stored result.
"""
from __future__ import annotations

import argparse


def add_params_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--params", metavar="FILE.toml",
                        help="solver parameters overriding solver/params.toml (same format; unknown names refused)")
    parser.add_argument("--setup", metavar="NAME",
                        help="a rig's setup: overrides only the parameters it names (after --params, before --param)")
    parser.add_argument("--setups", metavar="FILE.toml",
                        help="the setups file for --setup (default: the paper's rigs, rsm/data/bao2024/bao2024_setups.toml)")


def base_overrides(args, defaults: dict, load=None) -> tuple[dict, dict]:
    """``(overrides, provenance)``: the --params file's and the --setup's overrides, checked
    against the solver's ``defaults`` and, with ``load`` (the solver's parameter loader), its own
    rules (one-line RsmInputError), and what they came from."""
    from solver.interface import SolverInputError

    from ..errors import RsmInputError
    from ..runs.paramfiles import compose_overrides, read_params_file, resolve_setup

    file_overrides = read_params_file(args.params, defaults) if args.params else {}
    if args.params:
        warn_if_other_fidelity(args.params, getattr(args, "fidelity", None), getattr(args, "command", None))
    setup = resolve_setup(args.setup, args.setups, defaults)
    if load is not None:
        for what, values in ((f"--params {args.params}", file_overrides),
                             (f"--setup {args.setup}", compose_overrides(file_overrides, setup))):
            try:
                load(values or None)
            except SolverInputError as exc:
                raise RsmInputError(f"{what}: {exc}") from None
    provenance = {"params_file": args.params, "setup": setup.name if setup else None,
                  "setup_overrides": setup.as_dict() if setup else {}}
    return compose_overrides(file_overrides, setup), provenance


def warn_if_other_fidelity(path, fidelity: str | None, command: str | None) -> None:
    """One warning line on stderr when ``path`` was calibrated (``rsm calibrate --params-out``) at
    another fidelity than the one asked for: a fitted value absorbs that fidelity's discretisation
    error, so it holds at the fidelity it was fitted at (the shipped data's slip torque moves by 8%
    between coarse and default)."""
    import sys

    from ..runs.paramfiles import calibrated_fidelity

    fitted_at = calibrated_fidelity(path)
    if fitted_at is not None and fidelity is not None and fitted_at != fidelity:
        print(f"rsm {command or 'rsm'}: warning: {path} was calibrated at fidelity {fitted_at}, this uses {fidelity}; "
              f"calibrated values depend on the fidelity (pass --fidelity {fitted_at}, or calibrate at {fidelity})",
              file=sys.stderr)
