"""rsm design: write a design CSV (actual units) and its factor-range sidecar."""
from __future__ import annotations

import argparse
import sys

from ...designs import DESIGN_OPTIONS, DESIGN_TYPES, PRESETS, make_design, preset_design
from ...errors import ExtensionError, RsmInputError
from ...factors import load_factors_toml, parse_factor
from ...registry import file_of
from ..common import (add_force_option, add_json_option, add_output_option, check_overwrite, json_path, provenance,
                      say, write_json_output)

NAME = "design"
HELP = "make a design: a paper's preset or a standard type through pydoe"
DESCRIPTION = ("Write a design as CSV in actual units, with the factor ranges in a sidecar NAME.factors.json "
               "that rsm fit and rsm run read. Types: " + "; ".join(f"{k}: {m.HELP}" for k, m in DESIGN_TYPES.items()))


# type name -> the argparse actions of its own options (filled as the parser is built)
TYPE_OPTIONS: dict[str, tuple] = {}
# the types the shared --criterion means something to
CRITERION_TYPES = ("lhs", "optimal")


class _OptionsOf:
    """An argument group that records the options a design type adds to it."""

    def __init__(self, group):
        self.group, self.actions = group, []

    def add_argument(self, *args, **kwargs):
        action = self.group.add_argument(*args, **kwargs)
        self.actions.append(action)
        return action


def _check_type_options(args) -> None:
    """An option of another design type, or --criterion where it means nothing, would be ignored."""
    if args.criterion and args.type not in CRITERION_TYPES:
        raise RsmInputError(f"--criterion applies to --type {' or '.join(CRITERION_TYPES)}, not to {args.type}")
    own = {a.dest for a in TYPE_OPTIONS.get(args.type, ())}
    for kind, actions in TYPE_OPTIONS.items():
        for action in actions:
            if action.dest not in own and getattr(args, action.dest, action.default) != action.default:
                raise RsmInputError(f"{action.option_strings[0]} is an option of --type {kind}, "
                                    f"not of --type {args.type}")


def add_arguments(p):
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--preset", choices=sorted(PRESETS), help="a published design (bao2024: Table 6's 36 runs)")
    src.add_argument("--type", choices=sorted(DESIGN_TYPES), help="a standard design type")
    p.add_argument("--factor", action="append", default=[], metavar="NAME:LOW:HIGH",
                   help="a factor and its range in actual units (repeatable)")
    p.add_argument("--factors-file", metavar="TOML", help="factors as [factors.NAME] tables with low and high")
    p.add_argument("--center", type=int, help="centre runs to add (per block for a blocked CCD; default: pydoe's "
                   "for the type, 3 for a Box-Behnken of 3 or 4 factors, 8 for a CCD (4 per block), else 0)")
    p.add_argument("--replicates", type=int, default=1, help="copies of the whole design (default 1)")
    p.add_argument("--seed", type=int, help="randomise the run order with this seed (and seed LHS)")
    p.add_argument("--criterion", choices=["D", "I", "center", "maximin", "centermaximin", "correlation"],
                   help="optimal: D or I (default D); lhs: center|maximin|centermaximin|correlation (default none)")
    for module in DESIGN_TYPES.values():
        if hasattr(module, "add_arguments"):  # a type without options of its own has none
            recorder = _OptionsOf(p.add_argument_group(module.NAME))
            try:
                module.add_arguments(recorder)
            except argparse.ArgumentError as exc:  # e.g. a type's --force: an option rsm design has
                raise ExtensionError(f"design type {file_of(module)}: {exc}") from None
            TYPE_OPTIONS[module.NAME] = tuple(recorder.actions)
    add_output_option(p, "design CSV to write", required=True)
    add_force_option(p)
    add_json_option(p)


def files(args):
    """Inputs and outputs, for ``check_distinct_files``: a design keeps its factor sidecar beside it."""
    from ...factors import sidecar_path
    augment = getattr(args, "augment", None)
    return ({"--factors-file": args.factors_file, "--augment": augment,
             "the sidecar of --augment": sidecar_path(augment) if augment else None},
            {"-o": args.output, "the sidecar of -o": sidecar_path(args.output), "--json": args.json})


def run(args) -> int:
    from ...factors import is_sidecar, sidecar_path

    out = check_overwrite(args.output, args.force)
    check_overwrite(sidecar_path(out), args.force, is_sidecar, "a factor sidecar rsm wrote")
    json_path(args)
    if args.preset:
        if args.factor or args.factors_file:
            raise RsmInputError("--preset defines its own factors; drop --factor/--factors-file")
        given = [k for k, default in DESIGN_OPTIONS.items() if getattr(args, k, None) not in (None, default)]
        if given:  # a preset is a published design, run for run: a seed or centre points would be ignored
            raise RsmInputError(f"--preset {args.preset} is the published design as printed; "
                                f"--{given[0].replace('_', '-')} does not apply to it")
        design = preset_design(args.preset)
    else:
        factors = [parse_factor(s) for s in args.factor]
        if args.factors_file:
            factors += load_factors_toml(args.factors_file)
        _check_type_options(args)   # e.g. --blocks (ccd's) or --augment (optimal's) on another type
        design = make_design(args.type, factors, **{k: getattr(args, k) for k in DESIGN_OPTIONS if hasattr(args, k)})
    design.write(out)
    beyond = design.beyond_ranges()
    summary = {"path": str(out), "kind": design.kind, "runs": len(design.table),
               "factors": [f.to_dict() for f in design.factors], **design.info,
               "beyond_ranges": {k: list(v) for k, v in beyond.items()}, **provenance(args)}
    write_json_output(args, summary)
    facts = ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in design.info.items()
                      if k in ("blocks", "alpha", "centre_points", "d_efficiency_percent", "existing_runs", "candidates")
                      and (v or k != "centre_points"))
    say(args, f"wrote {out} ({len(design.table)} runs, {design.kind}{'; ' + facts if facts else ''})")
    if design.info.get("aliased"):   # written as asked, but a fit of the model it is for will be refused
        print(f"rsm design: warning: this design cannot estimate the {design.info['model']} model: "
              f"{', '.join(design.info['aliased'])} are linearly dependent on its runs"
              f"{'; add centre runs (--center)' if 'intercept' in design.info['aliased'] else ''}", file=sys.stderr)
    if beyond:   # by design for a circumscribed CCD, but a range may be a physical limit (a speed >= 0)
        ranges = {f.name: f for f in design.factors}
        say(args, "note: runs lie beyond the factor ranges: " + "; ".join(
            f"{k} {lo:.4g} to {hi:.4g} (range {ranges[k].low:g} to {ranges[k].high:g})" for k, (lo, hi) in beyond.items())
            + (("; orthogonal blocking needs the circumscribed CCD, so narrow the ranges to keep its axial runs inside"
                if design.info.get("blocks") else "; --face inscribed or faced keeps every run inside")
               if design.kind == "ccd" else ""))
    if design.info.get("centre_points", 0) > 1:   # a lab's pure error, but a deterministic solver repeats itself
        say(args, f"note: the {design.info['centre_points']} centre runs are replicates: for a lab they estimate the "
                  "pure error; the solver gives them identical responses (rsm run solves such a point once), so for a "
                  "solver campaign one is enough (--center 1)")
    return 0
