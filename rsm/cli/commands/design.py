"""rsm design: write a design CSV (actual units) and its factor-range sidecar."""
from __future__ import annotations

import json
from pathlib import Path

from ... import __version__
from ...designs import DESIGN_OPTIONS, DESIGN_TYPES, PRESETS, make_design, preset_design
from ...errors import RsmInputError
from ...factors import load_factors_toml, parse_factor
from ..io import command_line, ensure_writable, write_json_atomic

NAME = "design"
HELP = "make a design: a paper's preset or a standard type through pydoe"
DESCRIPTION = ("Write a design as CSV in actual units, with the factor ranges in a sidecar NAME.factors.json "
               "that rsm fit and rsm run read. Types: " + "; ".join(f"{k}: {m.HELP}" for k, m in DESIGN_TYPES.items()))


def add_arguments(p):
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--preset", choices=sorted(PRESETS), help="a published design (bao2024: Table 6's 36 runs)")
    src.add_argument("--type", choices=sorted(DESIGN_TYPES), help="a standard design type")
    p.add_argument("--factor", action="append", default=[], metavar="NAME:LOW:HIGH",
                   help="a factor and its range in actual units (repeatable)")
    p.add_argument("--factors-file", metavar="TOML", help="factors as [factors.NAME] tables with low and high")
    p.add_argument("--center", type=int, default=0, help="centre points to add (default 0)")
    p.add_argument("--replicates", type=int, default=1, help="copies of the whole design (default 1)")
    p.add_argument("--seed", type=int, help="randomise the run order with this seed (and seed LHS)")
    p.add_argument("--criterion", choices=["D", "I", "center", "maximin", "centermaximin", "correlation"],
                   help="optimal: D or I (default D); lhs: center|maximin|centermaximin|correlation (default none)")
    for module in DESIGN_TYPES.values():
        module.add_arguments(p.add_argument_group(module.NAME))
    p.add_argument("-o", "--output", required=True, help="design CSV to write")
    p.add_argument("--force", action="store_true", help="overwrite an existing output file")
    p.add_argument("--json", nargs="?", const="-", metavar="PATH", help="write a summary as JSON (to stdout without PATH)")


def run(args) -> int:
    out = ensure_writable(args.output)
    if out.exists() and not args.force:
        raise RsmInputError(f"{out} exists; pass --force to overwrite it")
    if args.preset:
        if args.factor or args.factors_file:
            raise RsmInputError("--preset defines its own factors; drop --factor/--factors-file")
        design = preset_design(args.preset)
    else:
        factors = [parse_factor(s) for s in args.factor]
        if args.factors_file:
            factors += load_factors_toml(args.factors_file)
        if args.blocks is not None and args.type != "ccd":
            raise RsmInputError("--blocks applies to --type ccd (orthogonally blocked central composite)")
        if (args.constraint or args.runs is not None or args.model) and args.type != "optimal":
            raise RsmInputError("--runs, --model and --constraint apply to --type optimal")
        if args.augment and args.type != "optimal":
            raise RsmInputError("--augment works with --type optimal (D-optimal runs added to the existing design)")
        if args.augment and Path(args.augment).resolve() == out.resolve():
            raise RsmInputError("-o must differ from --augment: the existing design is never overwritten")
        design = make_design(args.type, factors, **{k: getattr(args, k) for k in DESIGN_OPTIONS if hasattr(args, k)})
    design.write(out)
    summary = {"path": str(out), "kind": design.kind, "runs": len(design.table),
               "factors": [f.to_dict() for f in design.factors], **design.info, "command": command_line(args),
               "rsm_version": __version__}
    if args.json == "-":
        print(json.dumps(summary, indent=2))
    elif args.json:
        write_json_atomic(args.json, summary)
    else:
        facts = ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in design.info.items()
                          if k in ("blocks", "alpha", "d_efficiency_percent", "existing_runs", "candidates"))
        print(f"wrote {out} ({len(design.table)} runs, {design.kind}{'; ' + facts if facts else ''})")
    return 0
